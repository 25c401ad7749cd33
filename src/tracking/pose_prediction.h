#pragma once
// Latency prediction: where the stylus is now, from the samples so far. A sample is some milliseconds old by
// the time it is drawn (the device's latency, the wire, the queue, the frame: see sample_age.h); a brush
// cursor drawn at the newest sample trails a moving stylus by speed x age. Extrapolating each station's
// motion to the display time takes most of that trail away.
//
//  [X] Constant velocity and constant angular velocity per station: the velocity is the finite difference of
//      successive samples (optionally low-passed at velocity_cutoff_hz, first order, as the One Euro filter's
//      derivative); the predicted sample is the newest moved by v·h and turned by ω·h (axis-angle, tracker
//      frame), h the horizon.
//  [X] A gap longer than reset_gap_s, time going backwards or a station seen for the first time: no velocity,
//      the sample is returned as it is. Horizons are clamped to [0, max_horizon_s].
//  [X] Off for painting by default (paint must land where the stylus was measured); the painter uses it for
//      the cursor. docs/benchmarks.md (BM_CursorPrediction) gives the error it removes.
//  [X] Damping where the motion is not steady (acceleration_damping): the horizon shrinks with the velocity's
//      change, h' = h / (1 + (k·|a|·h / |v|)²), a the (low-passed) acceleration, so a steady motion is
//      extrapolated in full and a start, stop or reversal hardly at all; this cuts the tail (the 95th
//      percentile) that constant-velocity extrapolation has there (BM_CursorPrediction).
//  [ ] No acceleration term in the extrapolation itself, no Kalman filter.

#include <map>

#include "tracking/pose.h"

namespace scanpaint::tracking {

struct PredictionConfig {
  //! How far ahead predict() extrapolates (the sample's expected age when shown), seconds.
  double horizon_s = 0.02;
  //! Low-pass cutoff of the velocity estimate (Hz); 0 uses the last difference alone (exact for constant
  //! motion, but passes the tracker's noise through amplified by horizon / sample period).
  double velocity_cutoff_hz = 0;
  //! Longer horizons are clamped to this.
  double max_horizon_s = 0.1;
  //! A gap between samples of one station longer than this restarts its estimate.
  double reset_gap_s = 0.25;
  //! k of the damping above; 0: off (plain constant-velocity extrapolation).
  double acceleration_damping = 0;
};

//! Throws InvalidInput for a negative or non-finite horizon, cutoff, gap or damping.
void validate_prediction_config(const PredictionConfig& config);

class PosePrediction {
 public:
  //! Throws as validate_prediction_config.
  explicit PosePrediction(PredictionConfig config = {});

  //! Takes the sample into its station's estimate and returns it extrapolated by the configured horizon.
  PoseSample predict(const PoseSample& sample) { return predict(sample, config_.horizon_s); }
  //! As above with this horizon (clamped to [0, max_horizon_s]; NaN counts as 0).
  PoseSample predict(const PoseSample& sample, double horizon_s);
  //! Forgets every station's motion.
  void reset() { states_.clear(); }
  const PredictionConfig& config() const { return config_; }

 private:
  struct State {
    double t_s = 0;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  //!< rad/s, tracker frame
    Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();      //!< of `velocity`, low-passed as it is
    bool has_velocity = false;
    bool has_acceleration = false;
  };
  PredictionConfig config_;
  std::map<int, State> states_;
};

}  // namespace scanpaint::tracking
