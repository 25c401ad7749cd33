#pragma once
// The painter's application logic, with no window: the document (mesh, file, modified flag), the paint
// canvas and its undo, the brush, the camera, the mouse tools, the registration wizard, and what each frame
// draws and uploads. The GLFW window (window.h) and the tests drive it through the same calls; it talks to
// the GPU only through render::Renderer, so the tests run it on a NullRenderer.
//
// Errors never escape: a file that will not open, a brush that is out of range, a registration that cannot
// be solved become a message in messages() and the call returns false.

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "app/input.h"
#include "app/message_log.h"
#include "app/registration_wizard.h"
#include "core/mesh.h"
#include "paint/brush.h"
#include "paint/canvas.h"
#include "render/camera.h"
#include "render/mesh_sync.h"
#include "render/renderer.h"
#include "spatial/surface_query.h"
#include "tracking/pose.h"

namespace scanpaint::app {

//! What the left mouse button does.
enum class Tool {
  paint,         //!< paint along the cursor's ray into the mesh
  eyedropper,    //!< take the brush colour from the mesh under the cursor (also Alt + left)
  pick_pair,     //!< registration step 2: pick the mesh side of a pair
  move_samples,  //!< registration step 4: drag the samples (Shift: turn them)
};
const char* to_string(Tool tool);

struct FrameStats {
  double frame_ms = 0;            //!< as measured by the caller (window loop)
  render::FrameUpload upload;     //!< this frame's mesh upload
  std::size_t samples_painted = 0;  //!< paint samples applied since the previous frame
  std::uint64_t overlay_bytes = 0;
};

struct TrackerStats {
  std::string source;  //!< name and status, empty without a tracker
  double rate_hz = 0;
  double sample_age_ms = 0;
  double latency_ms = 0;
};

class Painter {
 public:
  explicit Painter(render::Renderer& renderer);
  ~Painter();
  Painter(const Painter&) = delete;
  Painter& operator=(const Painter&) = delete;

  // The document.
  //! Reads the mesh; on failure keeps the current one and reports the error. `progress` (may be null) hears
  //! about the reading and the index builds.
  bool open(const std::filesystem::path& path, const Progress* progress = nullptr);
  //! Takes a mesh made in memory; `name` is the path it saves to by default.
  bool set_mesh(Mesh mesh, const std::filesystem::path& name, const Progress* progress = nullptr);
  //! Writes PLY or GLB (by extension, atomically); anything else is refused with a message.
  bool save_as(const std::filesystem::path& path);
  //! Saves to the document's path when it is PLY or GLB, otherwise beside it as <stem>.ply.
  bool save();
  bool has_mesh() const { return mesh_ != nullptr; }
  const Mesh& mesh() const { return *mesh_; }
  const std::filesystem::path& path() const { return path_; }
  bool modified() const { return modified_; }
  //! The path save() would write.
  std::filesystem::path default_save_path() const;
  //! Opens the first file dropped on the window.
  bool drop_files(std::span<const std::filesystem::path> paths, const Progress* progress = nullptr);

  // The brush.
  const paint::Brush& brush() const { return brush_; }
  bool set_brush(const paint::Brush& brush);
  //! The brush's solid colour (its source), or nullopt when the source is a texture.
  std::optional<Rgba8> brush_color() const;
  bool set_brush_color(Rgba8 color);
  //! Multiplies every size of the brush ([ and ] step by 1.25).
  bool scale_brush(float factor);
  //! The mesh colour under pixel (x, y), interpolated across the hit triangle; nullopt off the mesh.
  std::optional<Rgba8> color_under(float x_px, float y_px) const;

  // Painting.
  //! One sample of the current stroke at a pose in mesh coordinates (mouse or tracker). Returns false and
  //! reports when the pose is unusable.
  bool paint_pose(const paint::BrushPose& pose);
  void end_stroke();
  bool undo();
  bool redo();
  bool can_undo() const { return canvas_ && canvas_->can_undo(); }
  bool can_redo() const { return canvas_ && canvas_->can_redo(); }
  std::size_t undo_depth() const { return canvas_ ? canvas_->history().undo_depth() : 0; }
  //! The brush pose the mouse would paint with at pixel (x, y): the tip where the ray meets the mesh
  //! (backed off along the ray for a cone, whose apex is the tip), pointing along the ray.
  std::optional<paint::BrushPose> mouse_pose(float x_px, float y_px) const;

  // Input, in window pixels with y down.
  void set_viewport(int width_px, int height_px);
  int viewport_width() const { return width_; }
  int viewport_height() const { return height_; }
  void mouse_button(MouseButton button, bool pressed, float x_px, float y_px, int modifiers);
  void mouse_move(float x_px, float y_px);
  void scroll(float steps);
  void key(Key key, int modifiers);
  Tool tool() const { return tool_; }
  void set_tool(Tool tool);

  // The tracker. Samples are in the source's units and the tracker frame; the wizard's alignment maps them.
  //! Feeds a frame's samples: collected as registration samples in step 1, averaged over a button press as
  //! the tracker side of a pair in step 2, painted with while the button is held once registered.
  void tracker_samples(std::span<const tracking::PoseSample> samples);
  //! Paint with the tracker (once registered) while its button is held.
  bool tracker_painting = true;
  void set_tracker_stats(const TrackerStats& stats) { tracker_stats_ = stats; }
  const TrackerStats& tracker_stats() const { return tracker_stats_; }
  //! The stylus pose in mesh coordinates from the newest sample, once registered.
  const std::optional<paint::BrushPose>& stylus_pose() const { return stylus_pose_; }

  RegistrationWizard* wizard() { return wizard_.get(); }
  const RegistrationWizard* wizard() const { return wizard_.get(); }
  //! The step-2 pick: the mesh point under pixel (x, y) becomes the mesh side of a pair.
  bool pick_pair_at(float x_px, float y_px);
  //! Wizard actions that may fail (reported): rough, horn, icp, auto, save, load.
  bool wizard_rough();
  bool wizard_horn();
  bool wizard_icp();
  //! Auto alignment; the scale from the units of tracker and mesh, else from `mesh_units_per_tracker_unit`.
  bool wizard_auto(std::optional<double> mesh_units_per_tracker_unit = std::nullopt);
  bool wizard_save(const std::filesystem::path& path);
  bool wizard_load(const std::filesystem::path& path);
  //! The units the tracker's samples are in (the source's), and the mesh's as the user declares them.
  LengthUnit tracker_units = LengthUnit::in;
  LengthUnit mesh_units = LengthUnit::unknown;

  // The view.
  render::OrbitCamera& camera() { return camera_; }
  const render::OrbitCamera& camera() const { return camera_; }
  void frame_mesh();
  //! Set by Ctrl+O; the window opens its file dialog and clears it.
  bool open_dialog_requested = false;
  //! A mesh the panels or a drop asked to open; the window opens it between frames, showing progress.
  std::optional<std::filesystem::path> pending_open;
  bool wireframe = false;
  bool show_samples = true;
  bool show_brush = true;
  //! Mean edge length of the mesh in pixels at the target's depth (paper §3: about a pixel or less).
  float mean_edge_pixels() const;

  //! Uploads what changed since the last frame (everything after a load), builds the overlay and draws.
  //! frame_ms is the caller's measure of the previous frame, for the stats.
  const FrameStats& draw_frame(double frame_ms = 0);
  const FrameStats& last_frame() const { return frame_stats_; }
  //! The frame description draw_frame() uses.
  render::FrameDesc frame_desc() const;
  render::Renderer& renderer() { return renderer_; }

  MessageLog& messages() { return messages_; }
  const MessageLog& messages() const { return messages_; }
  //! Painted samples since the mesh was loaded, and the mesh bytes all their frames uploaded.
  std::uint64_t total_samples_painted() const { return total_samples_; }

 private:
  bool adopt(std::unique_ptr<Mesh> mesh, const std::filesystem::path& path, const Progress* progress);
  void apply_changes(const paint::ChangeSet& changes, std::uint32_t attributes);
  std::optional<RayHit> hit_at(float x_px, float y_px) const;
  void build_overlay();
  void press_tool(float x, float y, int modifiers);
  template <typename F>
  bool guarded(const char* what, F&& action);

  render::Renderer& renderer_;
  render::MeshSync sync_;
  std::unique_ptr<Mesh> mesh_;
  std::unique_ptr<paint::Canvas> canvas_;
  std::unique_ptr<SurfaceQuery> picker_;
  std::unique_ptr<RegistrationWizard> wizard_;
  std::filesystem::path path_;
  bool modified_ = false;
  float mean_edge_ = 0;

  paint::Brush brush_;
  render::OrbitCamera camera_;
  int width_ = 1280, height_ = 800;
  Tool tool_ = Tool::paint;

  // Mouse state.
  bool left_down_ = false, right_down_ = false, middle_down_ = false;
  int drag_modifiers_ = 0;
  float mouse_x_ = 0, mouse_y_ = 0;
  bool mouse_painting_ = false;
  std::optional<paint::BrushPose> hover_pose_;

  // Tracker state.
  bool tracker_pressed_ = false;
  bool tracker_stroke_ = false;
  Vec3d press_sum_ = Vec3d::Zero();
  std::size_t press_count_ = 0;
  std::optional<paint::BrushPose> stylus_pose_;
  TrackerStats tracker_stats_;

  render::Overlay overlay_;
  FrameStats frame_stats_;
  std::size_t samples_since_frame_ = 0;
  std::uint64_t total_samples_ = 0;
  MessageLog messages_;
};

}  // namespace scanpaint::app
