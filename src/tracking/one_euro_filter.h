#pragma once
// The One Euro filter (Casiez, Roussel and Vogel, CHI 2012): a first-order low-pass whose cutoff rises with
// speed, so that a slow stylus is steady and a fast one does not lag. Off by default: calibration and
// registration want raw samples; the painter turns it on.
//
//   alpha(fc, dt) = 1 / (1 + 1 / (2 pi fc dt))
//   dx_hat = lowpass(derivative, alpha(derivative_cutoff_hz))
//   fc = min_cutoff_hz + beta * |dx_hat|,   x_hat = lowpass(x, alpha(fc))
//
// Position uses the norm of its velocity (units/s); orientation uses the angular speed (rad/s) and slerps.

#include <map>

#include "tracking/pose.h"

namespace scanpaint::tracking {

struct OneEuroConfig {
  bool enabled = false;
  double position_min_cutoff_hz = 1.0;
  double position_beta = 0.5;  //!< Hz per (tracker unit / s)
  double rotation_min_cutoff_hz = 1.0;
  double rotation_beta = 0.3;  //!< Hz per (rad / s)
  double derivative_cutoff_hz = 1.0;
  //! A gap longer than this (or time going backwards) restarts the filter instead of smoothing across it.
  double reset_gap_s = 0.5;
};

//! Throws InvalidInput for a cutoff <= 0, a negative beta or a non-finite value.
void validate_one_euro_config(const OneEuroConfig& config);

//! The smoothing factor of a first-order low-pass with cutoff fc (Hz) at time step dt (s).
double one_euro_alpha(double cutoff_hz, double dt_s);

//! Filters one scalar signal; the building block, exposed for tests and for other signals.
class OneEuroScalar {
 public:
  OneEuroScalar(double min_cutoff_hz, double beta, double derivative_cutoff_hz);
  double filter(double value, double t_s);
  void reset() { initialized_ = false; }

 private:
  double min_cutoff_hz_, beta_, derivative_cutoff_hz_;
  bool initialized_ = false;
  double previous_t_s_ = 0, x_hat_ = 0, dx_hat_ = 0;
};

//! Filters the poses of every station separately (keyed by PoseSample::station).
class OneEuroPoseFilter {
 public:
  //! Throws as validate_one_euro_config.
  explicit OneEuroPoseFilter(OneEuroConfig config = {});
  //! The smoothed sample (status gains pose_status::kFiltered), or the sample itself when disabled.
  PoseSample filter(const PoseSample& sample);
  void reset() { states_.clear(); }
  const OneEuroConfig& config() const { return config_; }

 private:
  struct State {
    double t_s = 0;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
    double speed_hat = 0;          // filtered |velocity|
    double angular_speed_hat = 0;  // filtered angular speed
  };
  OneEuroConfig config_;
  std::map<int, State> states_;
};

}  // namespace scanpaint::tracking
