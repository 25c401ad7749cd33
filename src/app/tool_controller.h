#pragma once
// The mouse and keyboard in the 3D view: the tools of the left button (paint, eyedropper, image plane,
// the registration's pair pick and sample drag), the camera on the right and middle buttons and the wheel,
// and the shortcuts. Input is in framebuffer pixels with y down (View). What it cannot do itself (the
// window's file dialog) goes to the CommandQueue.

#include <optional>

#include "app/brush_controller.h"
#include "app/command_queue.h"
#include "app/document.h"
#include "app/input.h"
#include "app/message_log.h"
#include "app/view.h"
#include "paint/brush.h"
#include "spatial/surface_query.h"

namespace scanpaint::app {

//! What the left mouse button does.
enum class Tool {
  paint,         //!< paint along the cursor's ray into the mesh
  eyedropper,    //!< take the brush colour from the mesh under the cursor (also Alt + left)
  pick_pair,     //!< registration step 2: pick the mesh side of a pair
  move_samples,  //!< registration step 4: drag the samples (Shift: turn them)
  //! The image texture's plane: drag moves it in the view plane, Shift+drag turns it, Ctrl+drag and the
  //! wheel scale it, Alt+click (or P anywhere) puts it on the surface under the cursor facing the camera.
  plane,
  //! Trace patch boundaries (curves/curve_tool.h): a drag becomes a curve along the surface, snapped into
  //! the network; Ctrl+Z and Ctrl+Shift+Z (Ctrl+Y) undo and redo curves, not paint, while it is chosen. The
  //! tracked stylus traces too (Document::set_curve_mode).
  curve,
};
const char* to_string(Tool tool);

class ToolController final : private DocumentObserver {
 public:
  //! Every argument must outlive the controller.
  ToolController(Document& document, BrushController& brushes, View& view, CommandQueue& commands,
                 MessageLog& messages);
  ~ToolController() override;
  ToolController(const ToolController&) = delete;
  ToolController& operator=(const ToolController&) = delete;

  void mouse_button(MouseButton button, bool pressed, float x_px, float y_px, int modifiers);
  void mouse_move(float x_px, float y_px);
  void scroll(float steps);
  void key(Key key, int modifiers);
  Tool tool() const { return tool_; }
  //! Ends a mouse stroke and a plane drag in progress; the curve tool puts the document in curve mode.
  void set_tool(Tool tool);

  //! The brush pose the mouse would paint with at pixel (x, y): the tip where the ray meets the mesh
  //! (backed off along the ray for a cone, whose apex is the tip, except with the curve tool, which traces
  //! the surface point itself), pointing along the ray.
  std::optional<paint::BrushPose> mouse_pose(float x_px, float y_px) const;
  //! The pose under the cursor as it last moved (the brush drawn there), nullopt off the mesh.
  const std::optional<paint::BrushPose>& hover_pose() const { return hover_pose_; }
  //! The mesh colour under pixel (x, y), interpolated across the hit triangle; nullopt off the mesh.
  std::optional<Rgba8> color_under(float x_px, float y_px) const;
  //! The step-2 pick: the mesh point under pixel (x, y) becomes the mesh side of a pair.
  bool pick_pair_at(float x_px, float y_px);
  //! Puts the image texture's plane at the surface point under pixel (x, y), facing the camera, upright in
  //! the view. Reports and returns false off the mesh or without an image texture.
  bool place_plane_at(float x_px, float y_px);
  //! Frames the document's mesh in the view (F).
  void frame_mesh();

 private:
  void document_opened(Document&) override;
  void strokes_closed(Document&) override { mouse_painting_ = false; }
  std::optional<spatial::RayHit> hit_at(float x_px, float y_px) const;
  void press_tool(float x, float y, int modifiers);
  void drag_plane(float dx, float dy);

  Document& document_;
  BrushController& brushes_;
  View& view_;
  CommandQueue& commands_;
  MessageLog& messages_;
  Tool tool_ = Tool::paint;
  bool left_down_ = false, right_down_ = false, middle_down_ = false;
  int drag_modifiers_ = 0;
  float mouse_x_ = 0, mouse_y_ = 0;
  bool mouse_painting_ = false;
  std::optional<paint::BrushPose> hover_pose_;
};

}  // namespace scanpaint::app
