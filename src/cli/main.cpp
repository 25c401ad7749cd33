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
