#include "render/overlay_shapes.h"

#include <cmath>
#include <numbers>

namespace scanpaint::render {

namespace {

// Two unit vectors perpendicular to the unit `axis` and to each other.
std::pair<Vec3f, Vec3f> perpendiculars(const Vec3f& axis) {
  const Vec3f helper = std::abs(axis.x()) < 0.9f ? Vec3f::UnitX() : Vec3f::UnitY();
  const Vec3f u = axis.cross(helper).normalized();
  return {u, axis.cross(u)};
}

void add_circle(Overlay& overlay, const Vec3f& center, const Vec3f& u, const Vec3f& v, float radius, Rgba8 color,
                int segments) {
  const float step = 2.0f * std::numbers::pi_v<float> / static_cast<float>(segments);
  for (int i = 0; i < segments; ++i) {
    const float a0 = step * static_cast<float>(i);
    const float a1 = step * static_cast<float>(i + 1);
    add_line(overlay, center + radius * (std::cos(a0) * u + std::sin(a0) * v),
             center + radius * (std::cos(a1) * u + std::sin(a1) * v), color);
  }
}

}  // namespace

void add_line(Overlay& overlay, const Vec3f& a, const Vec3f& b, Rgba8 color) {
  overlay.lines.push_back({a, color});
  overlay.lines.push_back({b, color});
}

void add_cross(Overlay& overlay, const Vec3f& p, float size, Rgba8 color) {
  const float h = 0.5f * size;
  for (int axis = 0; axis < 3; ++axis) {
    const Vec3f d = h * Vec3f::Unit(axis);
    add_line(overlay, p - d, p + d, color);
  }
}

void add_wire_sphere(Overlay& overlay, const Vec3f& center, float radius, Rgba8 color, int segments) {
  add_circle(overlay, center, Vec3f::UnitX(), Vec3f::UnitY(), radius, color, segments);
  add_circle(overlay, center, Vec3f::UnitY(), Vec3f::UnitZ(), radius, color, segments);
  add_circle(overlay, center, Vec3f::UnitZ(), Vec3f::UnitX(), radius, color, segments);
}

void add_wire_cylinder(Overlay& overlay, const Vec3f& base, const Vec3f& axis, float radius, float length,
                       Rgba8 color, int segments) {
  const auto [u, v] = perpendiculars(axis);
  const Vec3f top = base + length * axis;
  add_circle(overlay, base, u, v, radius, color, segments);
  add_circle(overlay, top, u, v, radius, color, segments);
  for (const Vec3f& side : {u, v, Vec3f(-u), Vec3f(-v)}) add_line(overlay, base + radius * side, top + radius * side, color);
}

void add_wire_cone(Overlay& overlay, const Vec3f& apex, const Vec3f& axis, float half_angle_rad, float length,
                   Rgba8 color, int segments) {
  const auto [u, v] = perpendiculars(axis);
  const Vec3f rim_center = apex + length * axis;
  const float rim_radius = length * std::tan(half_angle_rad);
  add_circle(overlay, rim_center, u, v, rim_radius, color, segments);
  for (const Vec3f& side : {u, v, Vec3f(-u), Vec3f(-v)}) add_line(overlay, apex, rim_center + rim_radius * side, color);
}

void add_stylus(Overlay& overlay, const Vec3f& tip, const Vec3f& direction, float length, Rgba8 color) {
  const Vec3f d = direction.normalized();
  add_line(overlay, tip, tip - length * d, color);
  const auto [u, v] = perpendiculars(d);
  add_circle(overlay, tip - 0.15f * length * d, u, v, 0.04f * length, color, 12);
  add_circle(overlay, tip - length * d, u, v, 0.06f * length, color, 12);
}

}  // namespace scanpaint::render
