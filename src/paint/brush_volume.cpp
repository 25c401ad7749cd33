#include "paint/brush_volume.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/errors.h"

namespace scanpaint::paint {
namespace {

bool finite(const Vec3f& v) { return v.allFinite(); }

void require_positive(float value, const char* name) {
  if (!(value > 0.0f) || !std::isfinite(value))
    throw InvalidInput(std::string("brush ") + name + " must be a positive finite number, got " +
                       std::to_string(value));
}

// Axial coordinate along the brush direction and distance from its axis.
struct AxialCoordinates {
  float axial;
  float radial;
};

AxialCoordinates axial_coordinates(const Vec3f& p, const BrushPose& pose) {
  const Vec3f v = p - pose.tip;
  const Vec3f d = pose.direction();
  const float axial = v.dot(d);
  const float radial_squared = std::max(0.0f, v.squaredNorm() - axial * axial);
  return {axial, std::sqrt(radial_squared)};
}

// Per-axis half extent of a disc of radius r whose normal is the unit vector d.
Vec3f disc_extent(const Vec3f& d, float r) {
  return Vec3f(r * std::sqrt(std::max(0.0f, 1.0f - d.x() * d.x())), r * std::sqrt(std::max(0.0f, 1.0f - d.y() * d.y())),
               r * std::sqrt(std::max(0.0f, 1.0f - d.z() * d.z())));
}

}  // namespace

BrushPose BrushPose::pointing(const Vec3f& tip, const Vec3f& direction) {
  if (!finite(tip)) throw InvalidInput("brush tip is not finite");
  if (!finite(direction) || !(direction.norm() > 0.0f))
    throw InvalidInput("brush direction must be finite and non-zero");
  BrushPose pose;
  pose.tip = tip;
  pose.orientation = Eigen::Quaternionf::FromTwoVectors(Vec3f::UnitX(), direction.normalized());
  return pose;
}

void validate_pose(const BrushPose& pose, const char* what) {
  if (!finite(pose.tip)) throw InvalidInput(std::string(what) + ": tip is not finite");
  const Eigen::Vector4f q = pose.orientation.coeffs();
  if (!q.allFinite()) throw InvalidInput(std::string(what) + ": orientation is not finite");
  if (std::abs(q.norm() - 1.0f) > 1e-3f)
    throw InvalidInput(std::string(what) + ": orientation is not a unit quaternion (norm " + std::to_string(q.norm()) +
                       ")");
}

Aabb BrushVolume::bounds(const BrushPose& pose) const {
  const Vec3f r = Vec3f::Constant(reach());
  Aabb box;
  box.min = pose.tip - r;
  box.max = pose.tip + r;
  return box;
}

SphereVolume::SphereVolume(float radius) : radius_(radius) { require_positive(radius, "radius"); }

float SphereVolume::signed_distance(const Vec3f& p, const BrushPose& pose) const {
  return (p - pose.tip).norm() - radius_;
}

CylinderVolume::CylinderVolume(float radius, float length) : radius_(radius), half_length_(0.5f * length) {
  require_positive(radius, "radius");
  require_positive(length, "length");
}

float CylinderVolume::signed_distance(const Vec3f& p, const BrushPose& pose) const {
  const AxialCoordinates c = axial_coordinates(p, pose);
  // The exact distance to a capped cylinder, from its 2D profile (radial, |axial|).
  const float qr = c.radial - radius_;
  const float qa = std::abs(c.axial) - half_length_;
  const float outside = std::hypot(std::max(qr, 0.0f), std::max(qa, 0.0f));
  const float inside = std::min(std::max(qr, qa), 0.0f);
  return outside + inside;
}

float CylinderVolume::reach() const { return std::hypot(radius_, half_length_); }
float CylinderVolume::size() const { return std::min(2.0f * radius_, 2.0f * half_length_); }

Aabb CylinderVolume::bounds(const BrushPose& pose) const {
  const Vec3f d = pose.direction();
  const Vec3f extent = half_length_ * d.cwiseAbs() + disc_extent(d, radius_);
  Aabb box;
  box.min = pose.tip - extent;
  box.max = pose.tip + extent;
  return box;
}

ConeVolume::ConeVolume(float half_angle_rad, float height) : height_(height), base_radius_(0) {
  if (!(half_angle_rad > 0.0f) || !(half_angle_rad < 0.5f * std::numbers::pi_v<float>))
    throw InvalidInput("brush cone half-angle must be between 0 and 90 degrees, got " +
                       std::to_string(half_angle_rad * 180.0f / std::numbers::pi_v<float>) + " degrees");
  require_positive(height, "height");
  base_radius_ = height * std::tan(half_angle_rad);
  if (!std::isfinite(base_radius_)) throw InvalidInput("brush cone base radius is not finite");
  slant_length_squared_ = base_radius_ * base_radius_ + height_ * height_;
}

float ConeVolume::signed_distance(const Vec3f& p, const BrushPose& pose) const {
  const AxialCoordinates c = axial_coordinates(p, pose);
  const float r = c.radial, a = c.axial;
  // In the (radial, axial) half-plane the cone is the triangle apex (0,0), rim (R,H), base centre (0,H); its
  // boundary there is the slant edge and the base edge (the axis is interior to the solid of revolution).
  const float t = std::clamp((r * base_radius_ + a * height_) / slant_length_squared_, 0.0f, 1.0f);
  const float slant_r = r - t * base_radius_, slant_a = a - t * height_;
  const float slant = slant_r * slant_r + slant_a * slant_a;
  const float base_r = r - std::min(r, base_radius_), base_a = a - height_;
  const float base = base_r * base_r + base_a * base_a;
  const float distance = std::sqrt(std::min(slant, base));
  const bool inside = a <= height_ && r * height_ <= a * base_radius_;
  return inside ? -distance : distance;
}

float ConeVolume::reach() const { return std::sqrt(slant_length_squared_); }
float ConeVolume::size() const { return std::min(2.0f * base_radius_, height_); }

Aabb ConeVolume::bounds(const BrushPose& pose) const {
  const Vec3f d = pose.direction();
  const Vec3f base_center = pose.tip + height_ * d;
  const Vec3f extent = disc_extent(d, base_radius_);
  Aabb box;
  box.extend(pose.tip);
  box.extend(base_center - extent);
  box.extend(base_center + extent);
  return box;
}

BrushVolume::AxialBall ConeVolume::enclosing_ball() const {
  // The cone is the hull of its apex and base circle: a wide one fits the ball of its base circle, a narrow
  // one the ball through apex and rim.
  if (base_radius_ >= height_) return {height_, base_radius_};
  const float c = (height_ * height_ + base_radius_ * base_radius_) / (2.0f * height_);
  return {c, c};
}

BrushShape scaled_shape(const BrushShape& shape, float factor) {
  BrushShape s = shape;
  s.radius *= factor;
  s.length *= factor;
  s.height *= factor;
  return s;
}

std::unique_ptr<BrushVolume> make_brush_volume(const BrushShape& shape) {
  switch (shape.kind) {
    case BrushShapeKind::sphere:
      return std::make_unique<SphereVolume>(shape.radius);
    case BrushShapeKind::cylinder:
      return std::make_unique<CylinderVolume>(shape.radius, shape.length);
    case BrushShapeKind::cone:
      return std::make_unique<ConeVolume>(shape.angle_deg * std::numbers::pi_v<float> / 180.0f, shape.height);
  }
  throw InvalidInput("unknown brush shape");
}

}  // namespace scanpaint::paint
