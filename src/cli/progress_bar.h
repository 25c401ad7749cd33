#pragma once
// Progress on stderr for the CLI: silent unless stderr is a terminal and the work has run for more than half
// a second, then one line redrawn in place.

#include <chrono>
#include <string>

#include "core/progress.h"

namespace scanpaint::cli {

class TerminalProgress final : public Progress {
 public:
  TerminalProgress();
  ~TerminalProgress() override;  // ends the line if anything was drawn
  void update(std::string_view stage, double fraction) const override;

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
  mutable bool drawn_ = false;
  mutable int last_percent_ = -1;
  mutable std::string last_stage_;
};

}  // namespace scanpaint::cli
