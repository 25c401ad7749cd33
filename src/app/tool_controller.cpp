#include "app/tool_controller.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace scanpaint::app {

const char* to_string(Tool tool) {
  switch (tool) {
    case Tool::paint:
      return "paint";
    case Tool::eyedropper:
      return "eyedropper";
    case Tool::pick_pair:
      return "pick pair";
    case Tool::move_samples:
      return "move samples";
    case Tool::plane:
      return "image plane";
    case Tool::curve:
      return "curve";
  }
  return "?";
}

ToolController::ToolController(Document& document, BrushController& brushes, View& view, CommandQueue& commands,
                               MessageLog& messages)
    : document_(document), brushes_(brushes), view_(view), commands_(commands), messages_(messages) {
  document_.add_observer(this);
}

ToolController::~ToolController() { document_.remove_observer(this); }

void ToolController::document_opened(Document&) {
  mouse_painting_ = false;
  hover_pose_.reset();
}

std::optional<spatial::RayHit> ToolController::hit_at(float x_px, float y_px) const {
  const spatial::SurfaceQuery* picker = document_.picker();
  if (!picker) return std::nullopt;
  const render::Ray ray = view_.pick_ray(x_px, y_px);
  return picker->intersect(ray.origin, ray.direction);
}

std::optional<Rgba8> ToolController::color_under(float x_px, float y_px) const {
  const auto hit = hit_at(x_px, y_px);
  if (!hit || !document_.mesh().has_colors()) return std::nullopt;
  const Mesh& mesh = document_.mesh();
  const Triangle& t = mesh.triangles[hit->face];
  const float w[3] = {1 - hit->u - hit->v, hit->u, hit->v};
  float rgba[4] = {0, 0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const Rgba8 c = mesh.colors[t[i]];
    rgba[0] += w[i] * c.r;
    rgba[1] += w[i] * c.g;
    rgba[2] += w[i] * c.b;
    rgba[3] += w[i] * c.a;
  }
  auto byte = [](float x) { return static_cast<std::uint8_t>(std::clamp(std::lround(x), 0L, 255L)); };
  return Rgba8{byte(rgba[0]), byte(rgba[1]), byte(rgba[2]), byte(rgba[3])};
}

std::optional<paint::BrushPose> ToolController::mouse_pose(float x_px, float y_px) const {
  const auto hit = hit_at(x_px, y_px);
  if (!hit) return std::nullopt;
  const render::Ray ray = view_.pick_ray(x_px, y_px);
  Vec3f tip = hit->point;
  // The cone's apex is the tip: hold it off the surface so that the cone's body meets it, like an airbrush.
  const paint::BrushShape& shape = brushes_.brush().shape;
  if (shape.kind == paint::BrushShapeKind::cone && tool_ != Tool::curve) tip -= 0.5f * shape.height * ray.direction;
  return paint::BrushPose::pointing(tip, ray.direction);
}

bool ToolController::pick_pair_at(float x_px, float y_px) {
  RegistrationWizard* wizard = document_.wizard();
  if (!wizard) return false;
  const auto hit = hit_at(x_px, y_px);
  if (!hit) {
    messages_.warning("pick a pair: the cursor is not over the mesh");
    return false;
  }
  wizard->pick_mesh_point(hit->point.cast<double>());
  return true;
}

bool ToolController::place_plane_at(float x_px, float y_px) {
  if (!brushes_.image_plane()) {
    messages_.warning("place the image plane: choose an image texture first");
    return false;
  }
  const auto hit = hit_at(x_px, y_px);
  if (!hit) {
    messages_.warning("place the image plane: the cursor is not over the mesh");
    return false;
  }
  // The plane's frame is the camera's: image right along the view's right, up along its up, normal towards
  // the eye.
  const Eigen::Matrix4f view = view_.camera.view();
  Eigen::Matrix3f frame;
  frame.col(0) = view.block<1, 3>(0, 0).transpose();
  frame.col(1) = view.block<1, 3>(1, 0).transpose();
  frame.col(2) = view.block<1, 3>(2, 0).transpose();
  return brushes_.place_plane(hit->point, Eigen::Quaternionf(frame).normalized());
}

void ToolController::frame_mesh() {
  if (document_.has_mesh()) view_.camera.frame(bounds(document_.mesh()));
}

void ToolController::drag_plane(float dx, float dy) {
  const auto current = brushes_.image_plane();
  if (!current) return;
  paint::TexturePlane plane = *current;
  const Eigen::Matrix4f view = view_.camera.view();
  const Vec3f right = view.block<1, 3>(0, 0).transpose();
  const Vec3f up = view.block<1, 3>(1, 0).transpose();
  if (drag_modifiers_ & modifier::kShift) {
    // As the samples turn (move_samples): half a degree per pixel, about the view's up and right axes.
    constexpr float kRadPerPx = 0.5f * std::numbers::pi_v<float> / 180.0f;
    const Eigen::Quaternionf turn = Eigen::Quaternionf(Eigen::AngleAxisf(dx * kRadPerPx, up)) *
                                    Eigen::Quaternionf(Eigen::AngleAxisf(dy * kRadPerPx, right));
    plane.rotation = (turn * plane.rotation.normalized()).normalized();
  } else if (drag_modifiers_ & modifier::kControl) {
    // Up grows it: e per 100 pixels.
    const float factor = std::exp(-dy / 100.0f);
    plane.width *= factor;
    plane.height *= factor;
  } else {
    plane.origin += (dx * right - dy * up) / view_.pixels_per_unit();
  }
  brushes_.preview_plane(plane);
}

void ToolController::set_tool(Tool tool) {
  if (mouse_painting_) document_.end_stroke();
  brushes_.commit_plane();
  tool_ = tool;
  document_.set_curve_mode(tool == Tool::curve);
}

void ToolController::press_tool(float x, float y, int modifiers) {
  if (!document_.has_mesh()) return;
  if (tool_ == Tool::plane) {
    if (modifiers & modifier::kAlt) place_plane_at(x, y);
    return;
  }
  if (tool_ == Tool::eyedropper || (modifiers & modifier::kAlt)) {
    if (const auto c = color_under(x, y)) brushes_.set_brush_color(*c);
    return;
  }
  switch (tool_) {
    case Tool::paint:
    case Tool::curve:  // the document traces instead of painting (curve mode)
      if (const auto pose = mouse_pose(x, y)) {
        document_.end_stroke();  // the sample below starts a new one
        mouse_painting_ = document_.paint(*pose);
      }
      break;
    case Tool::pick_pair:
      pick_pair_at(x, y);
      break;
    case Tool::move_samples:
    case Tool::eyedropper:
    case Tool::plane:
      break;
  }
}

void ToolController::mouse_button(MouseButton button, bool pressed, float x_px, float y_px, int modifiers) {
  mouse_x_ = x_px;
  mouse_y_ = y_px;
  drag_modifiers_ = modifiers;
  switch (button) {
    case MouseButton::left:
      left_down_ = pressed;
      if (pressed) {
        press_tool(x_px, y_px, modifiers);
      } else if (mouse_painting_) {
        document_.end_stroke();
      } else if (brushes_.plane_pending()) {
        brushes_.commit_plane();  // the brush takes the plane where the drag left it
      } else if (tool_ == Tool::move_samples && document_.wizard() && document_.wizard()->has_alignment()) {
        document_.registration_changed();  // the hand refinement of this drag
      }
      break;
    case MouseButton::right:
      right_down_ = pressed;
      break;
    case MouseButton::middle:
      middle_down_ = pressed;
      break;
  }
}

void ToolController::mouse_move(float x_px, float y_px) {
  const float dx = x_px - mouse_x_, dy = y_px - mouse_y_;
  mouse_x_ = x_px;
  mouse_y_ = y_px;
  if (right_down_) {
    if (drag_modifiers_ & modifier::kShift) {
      view_.camera.pan(dx, dy, view_.height);
    } else {
      view_.camera.orbit(dx, dy);
    }
  }
  if (middle_down_) view_.camera.pan(dx, dy, view_.height);
  const bool has_mesh = document_.has_mesh();
  hover_pose_ = has_mesh ? mouse_pose(x_px, y_px) : std::nullopt;
  if (!left_down_ || !has_mesh) return;
  if ((tool_ == Tool::paint || tool_ == Tool::curve) && !(drag_modifiers_ & modifier::kAlt)) {
    if (hover_pose_) {
      mouse_painting_ = document_.paint(*hover_pose_);
    } else if (mouse_painting_) {
      // Off the mesh: the stroke ends here rather than sweeping a line through the air to where it returns.
      document_.end_stroke();
    }
  } else if (tool_ == Tool::plane && !(drag_modifiers_ & modifier::kAlt)) {
    drag_plane(dx, dy);
  } else if (tool_ == Tool::move_samples && document_.wizard()) {
    RegistrationWizard& wizard = *document_.wizard();
    const Eigen::Matrix4f view = view_.camera.view();
    const Vec3d right = view.block<1, 3>(0, 0).transpose().cast<double>();
    const Vec3d up = view.block<1, 3>(1, 0).transpose().cast<double>();
    try {
      if (drag_modifiers_ & modifier::kShift) {
        constexpr double kRadPerPx = 0.5 * std::numbers::pi / 180.0;
        const Eigen::Quaterniond turn = Eigen::Quaterniond(Eigen::AngleAxisd(dx * kRadPerPx, up)) *
                                        Eigen::Quaterniond(Eigen::AngleAxisd(dy * kRadPerPx, right));
        wizard.rotate(turn.normalized());
      } else {
        const double units_per_px = 1.0 / view_.pixels_per_unit();
        wizard.translate(units_per_px * (dx * right - dy * up));
      }
    } catch (const std::exception& e) {
      messages_.error(std::string("move samples: ") + e.what());
    }
  }
}

void ToolController::scroll(float steps) {
  if (tool_ == Tool::plane && brushes_.image_plane()) {
    brushes_.scale_plane(std::pow(1.1f, steps));
  } else {
    view_.camera.zoom(steps);
  }
}

void ToolController::key(Key key, int modifiers) {
  const bool control = modifiers & modifier::kControl;
  const bool shift = modifiers & modifier::kShift;
  switch (key) {
    case Key::z:
      if (control && tool_ == Tool::curve) {
        shift ? document_.curve_redo() : document_.curve_undo();
      } else if (control) {
        shift ? document_.redo() : document_.undo();
      }
      break;
    case Key::y:
      if (control) tool_ == Tool::curve ? document_.curve_redo() : document_.redo();
      break;
    case Key::s:
      if (control) document_.save();
      break;
    case Key::o:
      if (control) commands_.push(ShowOpenDialogCommand{});
      break;
    case Key::w:
      if (!control) view_.wireframe = !view_.wireframe;
      break;
    case Key::f:
      if (!control) frame_mesh();
      break;
    case Key::p:
      if (!control) place_plane_at(mouse_x_, mouse_y_);
      break;
    case Key::left_bracket:
      brushes_.scale_brush(1.0f / 1.25f);
      break;
    case Key::right_bracket:
      brushes_.scale_brush(1.25f);
      break;
    case Key::escape:
      set_tool(Tool::paint);
      break;
    case Key::other:
      break;
  }
}

}  // namespace scanpaint::app
