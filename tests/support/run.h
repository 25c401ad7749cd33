#pragma once
// Runs a program (no shell) and captures its exit status, stdout and stderr; for tests of the CLI.

#include <string>
#include <vector>

namespace scanpaint::test {

struct RunResult {
  int exit_code = -1;  //!< exit status, or 128 + signal number if killed
  std::string out;
  std::string err;
};

RunResult run(const std::vector<std::string>& argv, const std::string& stdin_text = "");

//! The built `scanpaint` executable (SCANPAINT_CLI_PATH); fails the test if the build did not define it.
std::string cli_path();

}  // namespace scanpaint::test
