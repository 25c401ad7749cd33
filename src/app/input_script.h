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
//   stats PATH                   the frames drawn since the last stats as JSON (each frame's ms, the mesh
//                                triangles drawn and "full" or "lazy"; Painter::write_frame_stats)
//   quit
//
// The tracker, with no tracker: each sample is made from the surface point under a pixel (the mouse's ray,
// Painter::tracker_sample_at), mapped into the tracker frame through the registration's inverse, and fed to
// StylusInput::tracker_samples, the path a live tracker's samples take (tip offset already applied, as a source
// delivers them). Paint needs a registration first; without one a tracker command is an error.
//   registration identity        the tracker frame is the mesh frame (journaled; the wizard is done)
//   registration PATH            loads REG.json (a file named identity: ./identity)
//   tracker X Y down|up          one stylus sample at pixel (X, Y), button held (down) or not (up); a down
//                                sample off the mesh is not sent (the stylus is out of reach), an up one
//                                keeps the newest stylus pose
//   tracker_drag X0 Y0 X1 Y1 STEPS  tracker down at (X0, Y0) and STEPS more along to (X1, Y1), then up there

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "app/input.h"

namespace scanpaint::app {

struct ScriptCommand {
  enum class Kind {
    wait,
    move,
    press,
    release,
    key,
    scroll,
    screenshot,
    screenshot_ui,
    save,
    quit,
    tracker,
    registration,
    stats
  };
  Kind kind = Kind::wait;
  MouseButton button = MouseButton::left;
  Key key = Key::other;
  int modifiers = 0;
  float x = 0, y = 0;
  int frames = 0;
  float steps = 0;
  bool pressed = false;        //!< tracker: the stylus button
  std::filesystem::path path;  //!< registration: empty for identity
};

//! Parses a script; `name` is used in messages. Throws IoError naming the file and line for an unknown
//! command, a missing or malformed number, an unknown button, key or modifier.
std::vector<ScriptCommand> parse_input_script(std::string_view text, const std::filesystem::path& name);
//! Reads and parses the file; throws IoError when it cannot be read, or as parse_input_script.
std::vector<ScriptCommand> read_input_script(const std::filesystem::path& path);

class Painter;
//! Plays a command that goes to the painter (move, press, release, key, scroll, save, tracker,
//! registration, stats); wait, screenshots and quit are the window's and do nothing here. Returns false when the
//! command failed (a save, stats or registration refused, a tracker command with no registration), with a message
//! in the painter's log.
bool play_command(Painter& painter, const ScriptCommand& command);

}  // namespace scanpaint::app
