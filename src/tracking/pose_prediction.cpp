#include "tracking/pose_prediction.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"
#include "tracking/one_euro_filter.h"

namespace scanpaint::tracking {

void validate_prediction_config(const PredictionConfig& c) {
  const auto check = [](double value, const char* what) {
    if (!(value >= 0.0) || !std::isfinite(value))
      throw InvalidInput(std::string("prediction: ") + what + " must be finite and >= 0, got " + std::to_string(value));
  };
  check(c.horizon_s, "horizon_s");
  check(c.velocity_cutoff_hz, "velocity_cutoff_hz");
  check(c.max_horizon_s, "max_horizon_s");
  check(c.reset_gap_s, "reset_gap_s");
  check(c.acceleration_damping, "acceleration_damping");
}

PosePrediction::PosePrediction(PredictionConfig config) : config_(config) { validate_prediction_config(config_); }

PoseSample PosePrediction::predict(const PoseSample& sample, double horizon_s) {
  if (!sample.position.allFinite() || !sample.orientation.coeffs().allFinite() || !std::isfinite(sample.t_s))
    return sample;
  const Eigen::Quaterniond q = sample.orientation.normalized();
  auto [it, fresh] = states_.try_emplace(sample.station);
  State& s = it->second;
  const double dt = sample.t_s - s.t_s;
  if (fresh || !(dt >= 0.0) || dt > config_.reset_gap_s) {
    s = State{};
  } else if (dt > 0.0) {
    const Eigen::Vector3d v = (sample.position - s.position) / dt;
    // The rotation from the previous orientation to this one, in the tracker frame, as a rotation vector.
    Eigen::AngleAxisd turn((q * s.orientation.conjugate()).normalized());
    if (turn.angle() > M_PI) turn.angle() -= 2.0 * M_PI;
    const Eigen::Vector3d w = turn.axis() * (turn.angle() / dt);
    const bool had_velocity = s.has_velocity;
    const Eigen::Vector3d previous_velocity = s.velocity;
    const double a = config_.velocity_cutoff_hz > 0.0 ? one_euro_alpha(config_.velocity_cutoff_hz, dt) : 1.0;
    if (had_velocity && config_.velocity_cutoff_hz > 0.0) {
      s.velocity += a * (v - s.velocity);
      s.angular_velocity += a * (w - s.angular_velocity);
    } else {
      s.velocity = v;
      s.angular_velocity = w;
    }
    s.has_velocity = s.velocity.allFinite() && s.angular_velocity.allFinite();
    if (!s.has_velocity) s.velocity = s.angular_velocity = Eigen::Vector3d::Zero();
    // The velocity's change, low-passed like the velocity (none until two velocities were seen).
    if (had_velocity && s.has_velocity) {
      const Eigen::Vector3d accel = (s.velocity - previous_velocity) / dt;
      s.acceleration = s.has_acceleration ? Eigen::Vector3d(s.acceleration + a * (accel - s.acceleration)) : accel;
      s.has_acceleration = s.acceleration.allFinite();
      if (!s.has_acceleration) s.acceleration = Eigen::Vector3d::Zero();
    } else {
      s.has_acceleration = false;
      s.acceleration = Eigen::Vector3d::Zero();
    }
  }
  // dt == 0 (a second sample at the same time): the estimate stays, the pose is the newest.
  s.t_s = sample.t_s;
  s.position = sample.position;
  s.orientation = q;

  PoseSample out = sample;
  double h = std::isnan(horizon_s) ? 0.0 : std::clamp(horizon_s, 0.0, config_.max_horizon_s);
  if (!s.has_velocity || h == 0.0) return out;
  if (config_.acceleration_damping > 0.0 && s.has_acceleration) {
    // ratio = k |a| h / |v|: 0 for a steady motion; about 2 k h / dt at a reversal; without motion the
    // extrapolation vanishes (a still stylus that starts moving is not extrapolated on its first samples).
    const double speed = s.velocity.norm();
    const double change = config_.acceleration_damping * s.acceleration.norm() * h;
    const double ratio = speed > 0.0 ? change / speed : (change > 0.0 ? INFINITY : 0.0);
    h = std::isfinite(ratio) ? h / (1.0 + ratio * ratio) : 0.0;
    if (h == 0.0) return out;
  }
  out.position = sample.position + h * s.velocity;
  const double angle = s.angular_velocity.norm() * h;
  if (angle > 0.0) {
    out.orientation = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, s.angular_velocity.normalized())) * q).normalized();
  }
  out.status |= pose_status::kPredicted;
  return out;
}

}  // namespace scanpaint::tracking
