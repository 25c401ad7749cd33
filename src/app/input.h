#pragma once
// Window-independent input events: the GLFW layer translates its keys and buttons into these, and the tests
// send them directly.

namespace scanpaint::app {

enum class MouseButton { left, right, middle };

namespace modifier {
inline constexpr int kShift = 1;
inline constexpr int kControl = 2;
inline constexpr int kAlt = 4;
}  // namespace modifier

enum class Key { z, y, s, o, w, f, p, left_bracket, right_bracket, escape, other };

}  // namespace scanpaint::app
