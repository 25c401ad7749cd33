#pragma once
// One function per subcommand: each adds its CLI11 subcommand to the app and sets its callback. The
// callbacks throw scanpaint's exceptions; main() turns them into a message on stderr and exit status 1.

#include <CLI/CLI.hpp>

namespace scanpaint::cli {

void add_info_command(CLI::App& app);
void add_convert_command(CLI::App& app);

}  // namespace scanpaint::cli
