#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/errors.h"

int main(int argc, char** argv) {
  CLI::App app{"scanpaint: paint on scanned 3D surfaces with a tracked stylus"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "scanpaint 0.1.0");
  scanpaint::cli::add_info_command(app);
  scanpaint::cli::add_convert_command(app);
#ifdef SCANPAINT_HAVE_VOLUME
  scanpaint::cli::add_mesh_from_volume_command(app);
#endif
#ifdef SCANPAINT_HAVE_ATLAS
  scanpaint::cli::add_atlas_command(app);
#endif
#ifdef SCANPAINT_HAVE_RENDER
  scanpaint::cli::add_render_command(app);
#endif
#ifdef SCANPAINT_HAVE_APP
  scanpaint::cli::add_paint_command(app);
  scanpaint::cli::add_demo_command(app);
#endif
#ifdef SCANPAINT_HAVE_REGISTRATION
  scanpaint::cli::add_register_command(app);
#endif
#ifdef SCANPAINT_HAVE_TRACKING
  scanpaint::cli::add_emulate_command(app);
  scanpaint::cli::add_calibrate_tip_command(app);
  scanpaint::cli::add_record_command(app);
#endif
#ifdef SCANPAINT_HAVE_PROJECTOR
  scanpaint::cli::add_calibrate_projector_command(app);
#ifdef SCANPAINT_HAVE_TRACKING
  scanpaint::cli::add_emulate_projector_command(*app.get_subcommand("emulate"));
#endif
#endif
#if defined(SCANPAINT_HAVE_PROJECTOR) && defined(SCANPAINT_HAVE_RENDER) && defined(SCANPAINT_HAVE_REGISTRATION)
  scanpaint::cli::add_projector_view_command(app);
#endif
#ifdef SCANPAINT_HAVE_PAINT
  scanpaint::cli::add_replay_command(app);
#endif
#ifdef SCANPAINT_HAVE_CURVES
  scanpaint::cli::add_trace_command(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::RequiredError& e) {
    // "A subcommand is required" is all CLI11 says for a misspelt command: name it and list the commands.
    const std::vector<std::string> extras = app.remaining();
    if (!app.get_subcommands().empty() || extras.empty()) {
      app.exit(e);
      return 1;
    }
    std::cerr << "scanpaint: unknown command '" << extras.front() << "'; the commands are:";
    for (const CLI::App* sub : app.get_subcommands({})) std::cerr << " " << sub->get_name();
    std::cerr << "\nRun with --help for more information.\n";
    return 1;
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" of code 0. Every real one, a usage error included, exits 1 as the
    // README promises, not with CLI11's own codes (104-108 and so on).
    const int code = app.exit(e);
    return code == 0 ? 0 : 1;
  } catch (const scanpaint::IoError& e) {
    std::cerr << "scanpaint: error: " << e.what() << "\n";
    return 1;
  } catch (const scanpaint::InvalidInput& e) {
    std::cerr << "scanpaint: invalid input: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "scanpaint: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
