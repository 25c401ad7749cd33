#include <iostream>

#include "app/window.h"
#include "cli/commands.h"
#include "cli/option_checks.h"
#include "core/errors.h"
#include "render/gl_error.h"

namespace scanpaint::cli {

void add_paint_command(CLI::App& app) {
  struct Options {
    std::string mesh;
    app::WindowOptions window;
    std::string input_script;
    bool no_ui = false;
    bool no_vsync = false;
    bool no_cursor_prediction = false;
    double cursor_prediction_ms = 20;
    std::string projector, projector_screenshot;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("paint", "Open the painter window (OpenGL, GLFW, Dear ImGui)");
  cmd->add_option("MESH", options->mesh,
                  "Mesh to open (.ply .obj .off .stl .glb), a project, or a CT/MRI volume (.nii .nii.gz .nrrd .nhdr, a DICOM "
                  "folder) to make a mesh from; or drop one on the window");
  cmd->add_option("--width", options->window.width, "Window width")->check(CLI::Range(200, 16384));
  cmd->add_option("--height", options->window.height, "Window height")->check(CLI::Range(200, 16384));
  cmd->add_option("--play", options->input_script, "Replay input events from a script (see app/input_script.h)");
  cmd->add_flag("--no-ui", options->no_ui, "Hide the panels (only the 3D view)");
  cmd->add_flag("--no-vsync", options->no_vsync, "Do not wait for the display refresh");
  cmd->add_option("--cursor-prediction-ms", options->cursor_prediction_ms,
                  "Draw the stylus cursor where the tip will be this much later (the sample's age when shown; "
                  "paint is never predicted)")
      ->check(finite_number<double>())
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->add_flag("--no-cursor-prediction", options->no_cursor_prediction, "Draw the cursor at the newest sample");
  cmd->add_flag("--weld", options->window.weld,
                "Merge the mesh's vertices at exactly the same position when it opens as a new project "
                "(renumbers vertices; for GLB that splits corners)");
  cmd->add_option("--projector", options->projector,
                  "A calibrated projector (PROJECTOR.json from calibrate-projector): open its window at start, showing the "
                  "paint on the object");
  cmd->add_option("--projector-monitor", options->window.projector_monitor,
                  "The monitor the projector window goes fullscreen on (0 is the primary; with one monitor it is a window)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  cmd->add_option("--projector-screenshot", options->projector_screenshot,
                  "Write the projector's last image (PNG) when the painter closes");
  cmd->callback([options] {
    if (!options->projector.empty()) options->window.projector = options->projector;
    if (!options->projector_screenshot.empty()) options->window.projector_screenshot_on_exit = options->projector_screenshot;
    if (!options->mesh.empty()) options->window.mesh = options->mesh;
    if (!options->input_script.empty()) options->window.input_script = options->input_script;
    options->window.show_ui = !options->no_ui;
    options->window.vsync = !options->no_vsync;
    if (!options->no_cursor_prediction) {
      // A 20 Hz low-pass of the velocity: the tracker's noise is not thrown ahead with the cursor.
      options->window.cursor_prediction = tracking::PredictionConfig{options->cursor_prediction_ms * 1e-3, 20.0, 0.1, 0.25};
    }
    options->window.title = options->mesh.empty() ? "scanpaint" : "scanpaint: " + options->mesh;
    if (!app::display_available())
      throw InvalidInput("no display to open the painter on (DISPLAY is not set or cannot be reached); "
                         "`scanpaint demo --headless` and `scanpaint render` work without one");
    const int status = app::run_window(options->window);
    if (status != 0) throw InvalidInput("the painter's input script did not complete (see the messages above)");
  });
}

}  // namespace scanpaint::cli
