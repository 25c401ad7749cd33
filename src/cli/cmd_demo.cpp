#include <iostream>

#include "app/demo.h"
#include "app/window.h"
#include "cli/commands.h"
#include "core/errors.h"

namespace scanpaint::cli {

void add_demo_command(CLI::App& app) {
  struct Options {
    app::DemoOptions demo;
    std::string mesh, output, screenshot;
    bool headless = false;
    bool exit_when_done = false;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "The painter on the bunny, driven by the virtual Fastrak (headless without a display)");
  cmd->add_option("--mesh", options->mesh, "Mesh to paint instead of the glmark2 bunny");
  cmd->add_option("-o,--output", options->output, "Where the headless session writes (default scanpaint-demo)");
  cmd->add_flag("--headless", options->headless, "Run with no window even when a display is available");
  cmd->add_flag("--quick", options->demo.quick, "Fewer samples and faster strokes");
  cmd->add_option("--seed", options->demo.seed, "Seed of the virtual object's placement and noise");
  cmd->add_flag("--exit-when-done", options->exit_when_done, "Close the window when the demo has played");
  cmd->add_option("--screenshot", options->screenshot, "With --exit-when-done: the last frame's 3D view as PNG");
  cmd->callback([options] {
    if (!options->mesh.empty()) options->demo.mesh = options->mesh;
    if (!options->output.empty()) options->demo.output_dir = options->output;
    if (!std::filesystem::exists(options->demo.mesh))
      throw IoError(options->demo.mesh, "the demo mesh is missing (Debian package glmark2-data, or give --mesh)");
    if (options->headless || !app::display_available()) {
      if (!options->headless) std::cout << "no display: running the demo headless\n";
      app::run_headless_demo(options->demo, std::cout);
      return;
    }
    app::WindowOptions window;
    window.mesh = options->demo.mesh;
    window.fresh_project = app::demo_project_path(options->demo);
    window.title = "scanpaint demo: " + options->demo.mesh.filename().string();
    if (!options->screenshot.empty()) window.screenshot_on_exit = options->screenshot;
    bool failed = false;
    std::unique_ptr<app::DemoSession> session;
    bool reported = false;
    window.per_frame = [&](app::Painter& painter, app::TrackerSession& tracker) {
      if (!session) session = std::make_unique<app::DemoSession>(painter, tracker, options->demo);
      if (!session->step() && !reported) {
        reported = true;
        failed = session->phase() == app::DemoSession::Phase::failed;
        if (failed) {
          std::cerr << "scanpaint: demo failed: " << session->failure() << "\n";
        } else {
          app::print_report(session->report(), std::cout);
        }
        if (options->exit_when_done) return false;
      }
      return true;
    };
    app::run_window(window);
    if (failed) throw InvalidInput("the demo session failed");
  });
}

}  // namespace scanpaint::cli
