#pragma once
#include <stdexcept>

namespace scanpaint::render {

//! No usable OpenGL 3.3 context could be made, a shader did not compile, or GL reported an error. The
//! message names the step that failed.
class GlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace scanpaint::render
