#pragma once
// The painter window: GLFW (OpenGL 3.3 core), the renderer, Dear ImGui through the GLFW and OpenGL 3
// backends that Debian's libimgui-dev compiles into its library, and the main loop. Everything it does is
// handed to the Painter's pieces, TrackerSession and Gui; each frame it drains the Painter's command queue
// (open a file with progress drawn, the file dialog, recovery, quit). GLFW, the window, the callbacks and
// Dear ImGui are each held by an object that undoes them, in reverse order, however run_window ends.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "app/gui.h"
#include "app/painter.h"
#include "app/tracker_session.h"

namespace scanpaint::app {

struct WindowOptions {
  int width = 1280;
  int height = 800;
  //! A mesh or project to open (Document::open: a mesh opens as its project).
  std::optional<std::filesystem::path> mesh;
  //! With `mesh`: make a fresh project here from it instead (replacing one there), as the demo does.
  std::optional<std::filesystem::path> fresh_project;
  //! Events to replay (input_script.h), one per frame, after the mesh is shown.
  std::optional<std::filesystem::path> input_script;
  //! Weld the mesh's vertices at equal positions when it opens as a new project (Document::weld_on_open).
  bool weld = false;
  //! Draw the panels (off: only the 3D view).
  bool show_ui = true;
  //! Draw the stylus cursor extrapolated to the display time (StylusInput::set_cursor_prediction); unset: off.
  std::optional<tracking::PredictionConfig> cursor_prediction;
  //! Wait for the display's refresh between frames.
  bool vsync = true;
  //! Called every frame before drawing; returning false closes the window. When set, it (not the window)
  //! takes the tracker's samples and hands them to the painter. The demo drives its session here.
  std::function<bool(Painter&, TrackerSession&)> per_frame;
  //! The 3D view of the last frame is written here (PNG) when per_frame ends the session.
  std::optional<std::filesystem::path> screenshot_on_exit;
  std::string title = "scanpaint";
  //! A calibrated projector (PROJECTOR.json) whose window opens at start (projector_window.h); the Projector
  //! panel can load one later.
  std::optional<std::filesystem::path> projector;
  //! The monitor the projector window goes fullscreen on (an index into GLFW's monitor list, 0 the primary);
  //! with one monitor it is a window.
  int projector_monitor = 1;
  //! The projector's last image is written here (PNG) when the painter closes.
  std::optional<std::filesystem::path> projector_screenshot_on_exit;
};

//! True when a display server is named in the environment (DISPLAY or WAYLAND_DISPLAY) and GLFW can
//! connect to it.
bool display_available();

//! Opens the window and runs until it is closed (asking before discarding unsaved changes; a crash loses
//! nothing, the journal keeps them). Returns 0, or 1
//! when the input script failed. Throws render::GlError when no window with an OpenGL 3.3 core context can
//! be made, IoError for an unreadable input script.
int run_window(const WindowOptions& options);

}  // namespace scanpaint::app
