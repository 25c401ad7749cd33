#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/errors.h"

namespace scanpaint::render {

namespace {
constexpr float kDegToRad = std::numbers::pi_v<float> / 180.0f;
}

std::string_view up_axis_name(UpAxis axis) {
  switch (axis) {
    case UpAxis::pos_x: return "x";
    case UpAxis::neg_x: return "-x";
    case UpAxis::pos_y: return "y";
    case UpAxis::neg_y: return "-y";
    case UpAxis::pos_z: return "z";
    case UpAxis::neg_z: return "-z";
  }
  return "y";
}

std::optional<UpAxis> parse_up_axis(std::string_view name) {
  std::string lower;
  for (const char c : name) lower += (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
  if (!lower.empty() && lower.front() == '+') lower.erase(0, 1);
  for (const UpAxis axis : kAllUpAxes)
    if (lower == up_axis_name(axis)) return axis;
  return std::nullopt;
}

Eigen::Matrix3f mesh_from_y_up(UpAxis axis) {
  // Columns: where the canonical x (screen right at azimuth 0), y (up) and z (towards the eye) go; each a
  // proper rotation (determinant +1).
  Eigen::Matrix3f m;
  switch (axis) {
    case UpAxis::pos_y: m = Eigen::Matrix3f::Identity(); break;
    case UpAxis::neg_y: m << 1, 0, 0, 0, -1, 0, 0, 0, -1; break;
    case UpAxis::pos_z: m << 1, 0, 0, 0, 0, -1, 0, 1, 0; break;
    case UpAxis::neg_z: m << 1, 0, 0, 0, 0, 1, 0, -1, 0; break;
    case UpAxis::pos_x: m << 0, 1, 0, -1, 0, 0, 0, 0, 1; break;
    case UpAxis::neg_x: m << 0, -1, 0, 1, 0, 0, 0, 0, 1; break;
  }
  return m;
}

void OrbitCamera::frame(const Aabb& box) {
  if (box.empty()) {
    target = Vec3f::Zero();
    distance = 3.0f;
    return;
  }
  target = 0.5f * (box.min + box.max);
  const float radius = std::max(0.5f * box.diagonal(), 1e-6f);
  distance = radius / std::sin(0.5f * fov_y_deg * kDegToRad) * 1.05f;
}

Vec3f OrbitCamera::eye() const {
  const float el = std::clamp(elevation_deg, -89.0f, 89.0f) * kDegToRad;
  const float az = azimuth_deg * kDegToRad;
  return target +
         distance * (mesh_from_y_up(up) * Vec3f(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)));
}

Eigen::Matrix4f OrbitCamera::model() const {
  if (!(display_scale > 0.0f) || !std::isfinite(display_scale))
    throw InvalidInput("display scale " + std::to_string(display_scale) + " must be positive and finite");
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.topLeftCorner<3, 3>() *= display_scale;
  m.topRightCorner<3, 1>() = target - display_scale * target;
  return m;
}

Eigen::Matrix4f OrbitCamera::view() const {
  const Vec3f e = eye();
  const Vec3f f = (target - e).normalized();
  const Vec3f s = f.cross(mesh_from_y_up(up).col(1)).normalized();
  const Vec3f u = s.cross(f);
  Eigen::Matrix4f v = Eigen::Matrix4f::Identity();
  v.block<1, 3>(0, 0) = s.transpose();
  v.block<1, 3>(1, 0) = u.transpose();
  v.block<1, 3>(2, 0) = -f.transpose();
  v(0, 3) = -s.dot(e);
  v(1, 3) = -u.dot(e);
  v(2, 3) = f.dot(e);
  return v;
}

Eigen::Matrix4f OrbitCamera::projection(float aspect) const {
  const float near_plane = std::max(distance * 0.01f, 1e-6f);
  const float far_plane = distance * 100.0f;
  const float f = 1.0f / std::tan(0.5f * fov_y_deg * kDegToRad);
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = f / aspect;
  p(1, 1) = f;
  p(2, 2) = (far_plane + near_plane) / (near_plane - far_plane);
  p(2, 3) = 2.0f * far_plane * near_plane / (near_plane - far_plane);
  p(3, 2) = -1.0f;
  return p;
}

void OrbitCamera::orbit(float dx_px, float dy_px) {
  azimuth_deg = std::fmod(azimuth_deg - 0.4f * dx_px, 360.0f);
  elevation_deg = std::clamp(elevation_deg + 0.4f * dy_px, -89.0f, 89.0f);
}

void OrbitCamera::pan(float dx_px, float dy_px, int viewport_height_px) {
  const Eigen::Matrix4f v = view();
  const Vec3f right = v.block<1, 3>(0, 0).transpose();
  const Vec3f screen_up = v.block<1, 3>(1, 0).transpose();
  const float world_per_px =
      2.0f * distance * std::tan(0.5f * fov_y_deg * kDegToRad) / static_cast<float>(std::max(viewport_height_px, 1));
  target += world_per_px * (-dx_px * right + dy_px * screen_up);
}

void OrbitCamera::zoom(float steps) { distance = std::max(distance * std::exp(-steps / 8.0f), 1e-6f); }

Ray OrbitCamera::pick_ray(float x_px, float y_px, int width, int height) const {
  const Eigen::Matrix4f clip_from_mesh =
      projection(static_cast<float>(width) / static_cast<float>(std::max(height, 1))) * view() * model();
  const Eigen::Matrix4f mesh_from_clip = clip_from_mesh.inverse();
  const float ndc_x = 2.0f * x_px / static_cast<float>(width) - 1.0f;
  const float ndc_y = 1.0f - 2.0f * y_px / static_cast<float>(height);
  const Eigen::Vector4f near_h = mesh_from_clip * Eigen::Vector4f(ndc_x, ndc_y, -1.0f, 1.0f);
  const Eigen::Vector4f far_h = mesh_from_clip * Eigen::Vector4f(ndc_x, ndc_y, 1.0f, 1.0f);
  const Vec3f near_p = near_h.head<3>() / near_h.w();
  const Vec3f far_p = far_h.head<3>() / far_h.w();
  return {near_p, (far_p - near_p).normalized()};
}

std::optional<Eigen::Vector2f> OrbitCamera::project(const Vec3f& mesh_point, int width, int height) const {
  const Eigen::Matrix4f clip_from_mesh =
      projection(static_cast<float>(width) / static_cast<float>(std::max(height, 1))) * view() * model();
  const Eigen::Vector4f c = clip_from_mesh * mesh_point.homogeneous();
  if (c.w() <= 0.0f) return std::nullopt;
  const float ndc_x = c.x() / c.w();
  const float ndc_y = c.y() / c.w();
  return Eigen::Vector2f(0.5f * (ndc_x + 1.0f) * static_cast<float>(width),
                         0.5f * (1.0f - ndc_y) * static_cast<float>(height));
}

float OrbitCamera::pixels_per_unit_at_target(int height) const {
  return display_scale * static_cast<float>(height) / (2.0f * distance * std::tan(0.5f * fov_y_deg * kDegToRad));
}

}  // namespace scanpaint::render
