#include <cstdio>
#include <exception>
#include <iostream>

#include "cli/commands.h"
#include "core/errors.h"

int main(int argc, char** argv) {
  CLI::App app{"scanpaint: paint on scanned 3D surfaces with a tracked stylus"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "scanpaint 0.1.0");
  scanpaint::cli::add_info_command(app);
  scanpaint::cli::add_convert_command(app);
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
#endif
#ifdef SCANPAINT_HAVE_PAINT
  scanpaint::cli::add_replay_command(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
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
