#pragma once
// Progress reporting for long work. Library functions take a `const Progress*` that may be null; the CLI
// passes a terminal reporter that prints only when stderr is a terminal and the work has lasted more than
// half a second, and the app passes one that draws in the window.

#include <string_view>

namespace scanpaint {

class Progress {
 public:
  virtual ~Progress() = default;
  //! fraction in [0, 1] of the named stage.
  virtual void update(std::string_view stage, double fraction) const = 0;
};

inline void report(const Progress* progress, std::string_view stage, double fraction) {
  if (progress) progress->update(stage, fraction);
}

}  // namespace scanpaint
