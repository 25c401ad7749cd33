#pragma once
// Scripted input for the painter window: the same events a user makes, read from a file and fed to the
// window's event handlers one per frame, plus screenshots. For automation and for the real-window tests.
//
//   # comment
//   wait N                       N frames with no event
//   move X Y                     cursor to (X, Y), window pixels from the top left
//   press left|right|middle X Y [shift] [ctrl] [alt]
//   release left|right|middle X Y
//   drag X0 Y0 X1 Y1 STEPS       left press at (X0, Y0), STEPS moves to (X1, Y1), release
//   key KEY [shift] [ctrl] [alt] KEY: z y s o w f p [ ] escape
//   scroll STEPS
//   screenshot PATH              the 3D view (without the panels) as PNG
//   screenshot-ui PATH           the whole window as PNG
//   save PATH                    exports the painted mesh, as PLY or GLB
//   quit

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "app/input.h"

namespace scanpaint::app {

struct ScriptCommand {
  enum class Kind { wait, move, press, release, key, scroll, screenshot, screenshot_ui, save, quit };
  Kind kind = Kind::wait;
  MouseButton button = MouseButton::left;
  Key key = Key::other;
  int modifiers = 0;
  float x = 0, y = 0;
  int frames = 0;
  float steps = 0;
  std::filesystem::path path;
};

//! Parses a script; `name` is used in messages. Throws IoError naming the file and line for an unknown
//! command, a missing or malformed number, an unknown button, key or modifier.
std::vector<ScriptCommand> parse_input_script(std::string_view text, const std::filesystem::path& name);
//! Reads and parses the file; throws IoError when it cannot be read, or as parse_input_script.
std::vector<ScriptCommand> read_input_script(const std::filesystem::path& path);

}  // namespace scanpaint::app
