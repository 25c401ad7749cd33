#include "cli/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace scanpaint::cli {

TerminalProgress::TerminalProgress() : enabled_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()) {}

TerminalProgress::~TerminalProgress() {
  if (drawn_) std::fputc('\n', stderr);
}

void TerminalProgress::update(std::string_view stage, double fraction) const {
  if (!enabled_) return;
  if (std::chrono::steady_clock::now() - start_ < std::chrono::milliseconds(500)) return;
  const int percent = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * 100.0);
  if (percent == last_percent_ && stage == last_stage_) return;
  last_percent_ = percent;
  last_stage_ = stage;
  const int filled = percent * 30 / 100;
  std::fprintf(stderr, "\r%-12.*s [%-30.*s] %3d%%", static_cast<int>(stage.size()), stage.data(), filled,
               "##############################", percent);
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace scanpaint::cli
