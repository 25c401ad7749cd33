#pragma once
// An X server of a test's own for the window tests: Xvfb started with -displayfd, which writes its display
// number once it accepts connections (so a client never starts too early) and picks a free number itself.
// -noreset: by default the server resets when its last client disconnects, and a client connecting during the
// reset fails to open the display, more often the more loaded the machine (xvfb-run, used before, failed so
// three times in a row). Local connections need no authorization cookie.

#include <filesystem>
#include <string>

#include <sys/types.h>

namespace scanpaint::test {

class VirtualDisplay {
 public:
  //! Starts Xvfb with its output in `log`, and waits up to a minute for it to accept clients.
  explicit VirtualDisplay(const std::filesystem::path& log);
  //! Stops the server (SIGTERM) and waits for it.
  ~VirtualDisplay();
  VirtualDisplay(const VirtualDisplay&) = delete;
  VirtualDisplay& operator=(const VirtualDisplay&) = delete;

  bool ok() const { return !display_.empty(); }
  //! Why the server is not there (its log included), when !ok().
  const std::string& error() const { return error_; }
  //! ":N".
  const std::string& display() const { return display_; }
  //! A shell prefix that runs a command on this display, with LeakSanitizer off: the windowed painter runs
  //! Mesa's GLX driver, which is unloaded at exit and leaves allocations LeakSanitizer cannot attribute.
  std::string env() const { return "DISPLAY=" + display_ + " ASAN_OPTIONS=detect_leaks=0 "; }

 private:
  pid_t pid_ = -1;
  std::string display_;
  std::string error_;
};

//! True when the Xvfb program is installed (package xvfb).
bool have_xvfb();

}  // namespace scanpaint::test
