#pragma once
// The projector window (issue 16): a second GLFW window, fullscreen on a chosen monitor (windowed when there
// is only one monitor, as under Xvfb, or none is chosen), whose OpenGL context shares the painter's objects
// (made with the painter's window as its share). Each frame the painter's loop calls frame(): the
// projector's renderer (render::GlProjectorRenderer, made in this window's context) gets what changed in
// ProjectorOutput's mesh, draws it where the object will be at the display time, distortion pass
// included, and the image is blitted to the window (scaled when the window is not the projector's size). The
// Projector panel (draw_projector_panel) loads PROJECTOR.json, picks the monitor, shows and hides the window
// and sets the colour options.

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/projector_output.h"
#include "render/image.h"

struct GLFWwindow;

namespace scanpaint::app {

//! The monitors GLFW reports, by name, the primary first (needs GLFW started).
std::vector<std::string> monitor_names();

class ProjectorWindow {
 public:
  //! `share`: the painter's window, whose context is current again after every call.
  explicit ProjectorWindow(GLFWwindow* share);
  ~ProjectorWindow();
  ProjectorWindow(const ProjectorWindow&) = delete;
  ProjectorWindow& operator=(const ProjectorWindow&) = delete;

  //! Opens (or reopens) the window for the output's calibration: fullscreen on monitor `monitor` (an index
  //! into monitor_names()) when there are two or more monitors, else windowed. False, with an error message
  //! in `messages`, when there is no calibration or no window can be made.
  bool open(ProjectorOutput& output, std::optional<int> monitor, MessageLog& messages);
  void close();
  bool is_open() const;
  //! Draws the projector's frame for display at `display` and shows it (no vsync wait: the painter's window
  //! paces the loop). Closes the window when the user closed it or the calibration changed. Returns the
  //! drawing's time in milliseconds (0 when closed).
  double frame(ProjectorOutput& output, std::chrono::steady_clock::time_point display, MessageLog& messages);
  //! The projector image of the last frame (for scripts and tests).
  render::RgbaImage read_image();
  //! "fullscreen on HDMI-1 (1920x1080)", "windowed 960x540 (one monitor)", or "closed".
  const std::string& status() const { return status_; }
  //! The placement of the last frame (nullopt: the projector showed black).
  const std::optional<ProjectorPlacement>& last_placement() const { return last_placement_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  GLFWwindow* share_;
  std::string status_ = "closed";
  std::optional<ProjectorPlacement> last_placement_;
};

//! The Projector panel: PROJECTOR.json path and Load, the monitor, Show/Hide, paint only or the whole model,
//! compensation, prediction, and the window's status.
struct ProjectorPanel {
  std::string path = "PROJECTOR.json";
  int monitor = 1;
  void draw(ProjectorOutput& output, ProjectorWindow& window, MessageLog& messages);
};

}  // namespace scanpaint::app
