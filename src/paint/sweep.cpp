#include "paint/sweep.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/errors.h"

namespace scanpaint::paint {
namespace {

// Boxes are padded so that rounding in a containment test never puts a point inside the volume but outside
// every box.
constexpr float kBoxPadding = 1e-4f;
// Tips within reach are compared squared; the same relative slack as the boxes.
constexpr float kReachSlack = 1.0f + 2e-4f;
// A tracker glitch can ask for an absurd sweep; beyond this many substeps the request is refused.
constexpr double kMaxSubsteps = 1 << 20;

Aabb padded(Aabb box, float pad) {
  box.min -= Vec3f::Constant(pad);
  box.max += Vec3f::Constant(pad);
  return box;
}

}  // namespace

void BrushSweep::assign(const BrushVolume& volume, const BrushPose& from, const BrushPose& to) {
  volume_ = &volume;
  from_ = from;
  to_ = to;
  reach_ = volume.reach();
  reach_squared_ = reach_ * reach_ * kReachSlack;
  const std::optional<float> ball = volume.ball_radius();
  ball_radius_squared_ = ball ? *ball * *ball : -1.0f;
  segment_ = to.tip - from.tip;
  segment_length_squared_ = segment_.squaredNorm();
  const float segment_length = std::sqrt(segment_length_squared_);
  const float pad = kBoxPadding * reach_;
  set_up_direction(from.orientation, to.orientation);
  boxes_.clear();
  stations_.clear();
  substeps_ = 0;
  max_gap_ = 0;

  if (ball) {
    // Capsule: cover the segment with pieces no longer than the radius, each padded by the radius.
    const int pieces = std::max(1, static_cast<int>(std::ceil(segment_length / reach_)));
    for (int i = 0; i < pieces; ++i) {
      Aabb box;
      box.extend(from.tip + segment_ * (static_cast<float>(i) / static_cast<float>(pieces)));
      box.extend(from.tip + segment_ * (static_cast<float>(i + 1) / static_cast<float>(pieces)));
      boxes_.push_back(padded(box, reach_ + pad));
    }
    return;
  }

  // A body-fixed point of the brush moves at most |Δtip| + reach · angle between the two poses.
  const float angle = from.orientation.angularDistance(to.orientation);
  const double motion = static_cast<double>(segment_length) + static_cast<double>(reach_) * angle;
  const double step = 0.1 * static_cast<double>(volume.size());
  const double wanted = std::ceil(motion / step);
  if (!(wanted <= kMaxSubsteps))
    throw InvalidInput("brush sweep: the stroke moves " + std::to_string(motion) + " mesh units between samples, " +
                       "over a million substeps of a brush of size " + std::to_string(volume.size()));
  substeps_ = motion > 0 ? std::max(1, static_cast<int>(wanted)) : 0;
  max_gap_ = substeps_ > 0 ? static_cast<float>(motion / substeps_) : 0.0f;
  stations_.reserve(static_cast<std::size_t>(substeps_) + 1);
  for (int k = 0; k <= substeps_; ++k)
    stations_.push_back(substeps_ == 0 ? from : pose_at(static_cast<float>(k) / static_cast<float>(substeps_)));
  const BrushVolume::AxialBall ball_shape = volume.enclosing_ball();
  ball_radius_squared_slack_ = ball_shape.radius * ball_shape.radius * kReachSlack;
  ball_centres_.clear();
  for (const BrushPose& station : stations_)
    ball_centres_.push_back(station.tip + ball_shape.axial_offset * station.direction());

  // Group consecutive stations whose tips stay within one reach, and box each group.
  const float station_spacing = substeps_ > 0 ? segment_length / static_cast<float>(substeps_) : 0.0f;
  // A sweep that mostly turns has stations far closer than one reach: the ratio can pass any int (found by the
  // paint soak fuzzer), so it is capped at one group for the whole sweep before the conversion.
  const int group = station_spacing > 0
                        ? std::max(1, static_cast<int>(std::min(static_cast<double>(reach_) / station_spacing,
                                                                static_cast<double>(substeps_) + 1.0)))
                        : substeps_ + 1;
  for (int start = 0; start <= substeps_; start += group) {
    Aabb box;
    const int end = std::min(substeps_, start + group);  // groups share their end station
    for (int k = start; k <= end; ++k) {
      const Aabb b = volume.bounds(stations_[static_cast<std::size_t>(k)]);
      box.extend(b.min);
      box.extend(b.max);
    }
    boxes_.push_back(padded(box, pad));
    if (end == substeps_) break;
  }
}

void BrushSweep::set_up_direction(const Eigen::Quaternionf& q0, const Eigen::Quaternionf& q1) {
  // q(s) = q0 · rotation(axis, s · angle), the relative rotation taken the short way round as slerp does.
  Eigen::Quaternionf relative = q0.conjugate() * q1;
  if (relative.w() < 0) relative.coeffs() = -relative.coeffs();
  const float sine_half = relative.vec().norm();
  turn_angle_ = 2.0f * std::atan2(sine_half, relative.w());
  const Vec3f x = Vec3f::UnitX();
  if (!(sine_half > 1e-7f) || !(turn_angle_ > 0.0f)) {
    turn_angle_ = 0;
    dir_axis_ = Vec3f::Zero();
    dir_cos_ = q0 * x;
    dir_sin_ = Vec3f::Zero();
    return;
  }
  const Vec3f axis = relative.vec() / sine_half;
  const Vec3f along = axis * axis.dot(x);
  dir_axis_ = q0 * along;
  dir_cos_ = q0 * (x - along);
  dir_sin_ = q0 * axis.cross(x);
}

Vec3f BrushSweep::direction_at(float s) const {
  if (turn_angle_ == 0.0f) return dir_cos_;
  const float angle = s * turn_angle_;
  return dir_axis_ + std::cos(angle) * dir_cos_ + std::sin(angle) * dir_sin_;
}

BrushPose BrushSweep::pose_at(float s) const {
  BrushPose pose;
  pose.tip = from_.tip + s * segment_;
  pose.orientation = from_.orientation.slerp(s, to_.orientation);
  return pose;
}

bool BrushSweep::contains(const Vec3f& p, Hit& hit) const {
  return ball_radius_squared_ >= 0 ? contains_capsule(p, hit) : contains_substeps(p, hit);
}

bool BrushSweep::contains_capsule(const Vec3f& p, Hit& hit) const {
  const Vec3f from_tip = p - from_.tip;
  float s = 0;
  if (segment_length_squared_ > 0) s = std::clamp(from_tip.dot(segment_) / segment_length_squared_, 0.0f, 1.0f);
  const float distance_squared = (from_tip - s * segment_).squaredNorm();
  if (distance_squared > ball_radius_squared_) return false;
  hit.s = s;
  hit.tip_distance = std::sqrt(distance_squared);
  return true;
}

bool BrushSweep::contains_substeps(const Vec3f& p, Hit& hit) const {
  int first = 0, last = substeps_;
  if (segment_length_squared_ > 0) {
    // Stations are evenly spaced along the segment: only those within reach of p need a test.
    const Vec3f from_tip = p - from_.tip;
    const float s = from_tip.dot(segment_) / segment_length_squared_;
    const float off_axis_squared = (from_tip - s * segment_).squaredNorm();
    if (off_axis_squared > reach_squared_) return false;
    const float half = std::sqrt((reach_squared_ - off_axis_squared) / segment_length_squared_);
    const float n = static_cast<float>(substeps_);
    const float lo = std::clamp((s - half) * n, -1.0f, n + 1.0f);
    const float hi = std::clamp((s + half) * n, -1.0f, n + 1.0f);
    first = std::max(0, static_cast<int>(std::floor(lo)) - 1);
    last = std::min(substeps_, static_cast<int>(std::ceil(hi)) + 1);
  }
  float best = std::numeric_limits<float>::infinity();
  int best_k = -1;
  for (int k = first; k <= last; ++k) {
    const BrushPose& station = stations_[static_cast<std::size_t>(k)];
    const float tip_distance_squared = (p - station.tip).squaredNorm();
    if (tip_distance_squared > reach_squared_ || tip_distance_squared >= best) continue;
    if ((p - ball_centres_[static_cast<std::size_t>(k)]).squaredNorm() > ball_radius_squared_slack_) continue;
    if (volume_->signed_distance(p, station) <= 0.0f) {
      best = tip_distance_squared;
      best_k = k;
    }
  }
  if (best_k < 0) return false;
  hit.s = substeps_ > 0 ? static_cast<float>(best_k) / static_cast<float>(substeps_) : 0.0f;
  hit.tip_distance = std::sqrt(best);
  return true;
}

}  // namespace scanpaint::paint
