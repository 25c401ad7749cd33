#include "tracking/one_euro_filter.h"

#include <cmath>
#include <numbers>
#include <string>

#include "core/errors.h"

namespace scanpaint::tracking {

void validate_one_euro_config(const OneEuroConfig& c) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidInput(std::string("one euro filter: ") + name + " must be > 0");
  };
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v)) throw InvalidInput(std::string("one euro filter: ") + name + " must be >= 0");
  };
  positive(c.position_min_cutoff_hz, "position_min_cutoff_hz");
  positive(c.rotation_min_cutoff_hz, "rotation_min_cutoff_hz");
  positive(c.derivative_cutoff_hz, "derivative_cutoff_hz");
  positive(c.reset_gap_s, "reset_gap_s");
  non_negative(c.position_beta, "position_beta");
  non_negative(c.rotation_beta, "rotation_beta");
}

double one_euro_alpha(double cutoff_hz, double dt_s) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt_s);
}

OneEuroScalar::OneEuroScalar(double min_cutoff_hz, double beta, double derivative_cutoff_hz)
    : min_cutoff_hz_(min_cutoff_hz), beta_(beta), derivative_cutoff_hz_(derivative_cutoff_hz) {
  if (!(min_cutoff_hz > 0) || !(derivative_cutoff_hz > 0) || !(beta >= 0)) {
    throw InvalidInput("one euro filter: cutoffs must be > 0 and beta >= 0");
  }
}

double OneEuroScalar::filter(double value, double t_s) {
  if (!initialized_ || t_s < previous_t_s_) {
    initialized_ = true;
    previous_t_s_ = t_s;
    x_hat_ = value;
    dx_hat_ = 0;
    return value;
  }
  const double dt = t_s - previous_t_s_;
  if (dt <= 0) return x_hat_;
  const double dx = (value - x_hat_) / dt;
  dx_hat_ += one_euro_alpha(derivative_cutoff_hz_, dt) * (dx - dx_hat_);
  const double cutoff = min_cutoff_hz_ + beta_ * std::abs(dx_hat_);
  x_hat_ += one_euro_alpha(cutoff, dt) * (value - x_hat_);
  previous_t_s_ = t_s;
  return x_hat_;
}

OneEuroPoseFilter::OneEuroPoseFilter(OneEuroConfig config) : config_(config) { validate_one_euro_config(config_); }

PoseSample OneEuroPoseFilter::filter(const PoseSample& sample) {
  if (!config_.enabled) return sample;
  PoseSample out = sample;
  out.status |= pose_status::kFiltered;
  auto it = states_.find(sample.station);
  const double dt = it == states_.end() ? 0.0 : sample.t_s - it->second.t_s;
  if (it == states_.end() || dt < 0 || dt > config_.reset_gap_s) {
    State s;
    s.t_s = sample.t_s;
    s.position = sample.position;
    s.orientation = sample.orientation.normalized();
    states_[sample.station] = s;
    return out;
  }
  State& s = it->second;
  if (dt == 0) {
    out.position = s.position;
    out.orientation = s.orientation;
    return out;
  }
  const double alpha_d = one_euro_alpha(config_.derivative_cutoff_hz, dt);

  const double speed = (sample.position - s.position).norm() / dt;
  s.speed_hat += alpha_d * (speed - s.speed_hat);
  const double alpha_p = one_euro_alpha(config_.position_min_cutoff_hz + config_.position_beta * s.speed_hat, dt);
  s.position += alpha_p * (sample.position - s.position);

  const Eigen::Quaterniond q = sample.orientation.normalized();
  const double angular_speed = s.orientation.angularDistance(q) / dt;
  s.angular_speed_hat += alpha_d * (angular_speed - s.angular_speed_hat);
  const double alpha_r =
      one_euro_alpha(config_.rotation_min_cutoff_hz + config_.rotation_beta * s.angular_speed_hat, dt);
  s.orientation = s.orientation.slerp(alpha_r, q).normalized();
  s.t_s = sample.t_s;

  out.position = s.position;
  out.orientation = s.orientation;
  return out;
}

}  // namespace scanpaint::tracking
