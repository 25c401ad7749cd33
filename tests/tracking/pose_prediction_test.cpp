// Latency prediction: exact on constant linear and angular motion (closed form), per station, restarting on
// gaps, and a low-passed velocity that beats the last difference on noisy samples.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/errors.h"
#include "tracking/pose_prediction.h"

namespace scanpaint::tracking {
namespace {

// p(t) = p0 + v t, q(t) = exp(w t) q0: the motion a constant-velocity predictor must get exactly.
struct Motion {
  Eigen::Vector3d p0{1.0, -2.0, 0.5}, v{0.3, 0.1, -0.4};
  Eigen::Vector3d w{0.2, -0.5, 0.9};  // rad/s
  Eigen::Quaterniond q0 = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  PoseSample at(double t, int station = 1) const {
    PoseSample s;
    s.t_s = t;
    s.station = station;
    s.position = p0 + v * t;
    s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * t, w.normalized())) * q0;
    return s;
  }
};

TEST(PosePrediction, ExactOnConstantLinearAndAngularMotion) {
  const Motion m;
  PosePrediction p({0.025, 0.0, 0.1, 0.25});
  const PoseSample first = p.predict(m.at(1.0));
  EXPECT_EQ(first.position, m.at(1.0).position) << "one sample: no velocity yet";
  EXPECT_EQ(first.status & pose_status::kPredicted, 0u);
  for (int k = 1; k <= 30; ++k) {
    const double t = 1.0 + k / 120.0;
    const PoseSample out = p.predict(m.at(t));
    const PoseSample truth = m.at(t + 0.025);
    EXPECT_NEAR((out.position - truth.position).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR(out.orientation.angularDistance(truth.orientation), 0.0, 1e-9) << k;
    EXPECT_NE(out.status & pose_status::kPredicted, 0u);
    EXPECT_EQ(out.t_s, t) << "the time stamp stays the sample's";
  }
  // Another horizon for the same sample history.
  const PoseSample later = p.predict(m.at(1.3), 0.05);
  EXPECT_NEAR((later.position - m.at(1.35).position).norm(), 0.0, 1e-9);
}

TEST(PosePrediction, StationsKeepTheirOwnMotion) {
  const Motion a;
  Motion b;
  b.v = {-1.0, 0.0, 0.2};
  b.w = {0.0, 0.0, -1.5};
  PosePrediction p({0.02, 0.0, 0.1, 0.25});
  for (int k = 0; k < 10; ++k) {
    const double t = k / 120.0;
    const PoseSample pa = p.predict(a.at(t, 1));
    const PoseSample pb = p.predict(b.at(t, 2));
    if (k == 0) continue;
    EXPECT_NEAR((pa.position - a.at(t + 0.02).position).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR((pb.position - b.at(t + 0.02).position).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR(pb.orientation.angularDistance(b.at(t + 0.02).orientation), 0.0, 1e-9) << k;
  }
}

TEST(PosePrediction, GapsTimeGoingBackAndBadHorizonsGiveTheSampleItself) {
  const Motion m;
  PosePrediction p({0.02, 0.0, 0.05, 0.25});
  p.predict(m.at(0.0));
  p.predict(m.at(0.01));
  EXPECT_NE(p.predict(m.at(0.02)).position, m.at(0.02).position);
  // A gap past reset_gap_s: the next sample starts afresh.
  EXPECT_EQ(p.predict(m.at(0.5)).position, m.at(0.5).position);
  EXPECT_NE(p.predict(m.at(0.51)).position, m.at(0.51).position);
  // Time going backwards restarts too.
  EXPECT_EQ(p.predict(m.at(0.2)).position, m.at(0.2).position);
  // Horizons: NaN is 0, beyond the maximum is clamped to it.
  p.predict(m.at(0.21));
  EXPECT_EQ(p.predict(m.at(0.22), std::nan("")).position, m.at(0.22).position);
  EXPECT_NEAR((p.predict(m.at(0.23), 10.0).position - m.at(0.28).position).norm(), 0.0, 1e-9);
  // A NaN pose passes through untouched and does not poison the estimate.
  PoseSample bad = m.at(0.24);
  bad.position.x() = std::nan("");
  EXPECT_TRUE(std::isnan(p.predict(bad).position.x()));
  EXPECT_NEAR((p.predict(m.at(0.25), 0.02).position - m.at(0.27).position).norm(), 0.0, 1e-9);
  p.reset();
  EXPECT_EQ(p.predict(m.at(0.26)).position, m.at(0.26).position);
}

TEST(PosePrediction, ALowPassedVelocityBeatsTheLastDifferenceOnNoisySamples) {
  const Motion m;
  PosePrediction raw({0.03, 0.0, 0.1, 0.25}), smooth({0.03, 10.0, 0.1, 0.25});
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.002);
  double raw_error = 0, smooth_error = 0;
  for (int k = 0; k < 1200; ++k) {
    const double t = k / 120.0;
    PoseSample s = m.at(t);
    s.position += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const Eigen::Vector3d truth = m.at(t + 0.03).position;
    const double e_raw = (raw.predict(s).position - truth).squaredNorm();
    const double e_smooth = (smooth.predict(s).position - truth).squaredNorm();
    if (k >= 120) {
      raw_error += e_raw;
      smooth_error += e_smooth;
    }
  }
  // The last difference carries the noise times horizon / period (3.6 here); the low-pass a fraction of it.
  EXPECT_LT(smooth_error, 0.5 * raw_error);
}

// Damping by acceleration: a steady motion is extrapolated in full (exact, as without damping); where the stylus
// stops, the low-passed velocity lags for a few samples and plain extrapolation overshoots the stop point, while
// the damped one holds back (the velocity's change damps the horizon). What no causal predictor can know, the
// sample at which the stop happens, is the same for both.
TEST(PosePrediction, DampingLeavesSteadyMotionExactAndHoldsBackWhereTheStylusStops) {
  const Motion m;
  PosePrediction steady({0.025, 0.0, 0.1, 0.25, 1.0});
  for (int k = 0; k <= 30; ++k) {
    const double t = 1.0 + k / 120.0;
    const PoseSample out = steady.predict(m.at(t));
    if (k < 2) continue;  // a velocity, then its change, must be seen first
    EXPECT_NEAR((out.position - m.at(t + 0.025).position).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR(out.orientation.angularDistance(m.at(t + 0.025).orientation), 0.0, 1e-9) << k;
  }
  // Along +X at 1 unit/s until t = 0.5 s, then still.
  auto x_at = [](double t) { return std::min(t, 0.5); };
  PosePrediction plain({0.025, 20.0, 0.1, 0.25}), damped({0.025, 20.0, 0.1, 0.25, 1.0});
  double plain_after = 0, damped_after = 0;
  for (int k = 0; k <= 90; ++k) {
    const double t = k / 120.0;
    PoseSample s;
    s.t_s = t;
    s.position = Eigen::Vector3d(x_at(t), 0, 0);
    const double truth = x_at(t + 0.025);
    const double e_plain = std::abs(plain.predict(s).position.x() - truth);
    const double e_damped = std::abs(damped.predict(s).position.x() - truth);
    if (k > 60) {  // after the stop was seen: plain carries the lagging velocity beyond the stop point
      plain_after += e_plain;
      damped_after += e_damped;
    }
    if (k >= 20 && k <= 57) EXPECT_NEAR(e_damped, e_plain, 1e-9) << "steady stretch, sample " << k;
  }
  // Plain: about 0.012 + 0.006 + 0.003 + ... (half the velocity left each sample); damped: a tenth of it.
  EXPECT_GT(plain_after, 0.015);
  EXPECT_LT(damped_after, 0.3 * plain_after);
  EXPECT_THROW(PosePrediction({0.01, 0.0, 0.1, 0.25, -1.0}), InvalidInput);
  EXPECT_THROW(PosePrediction({0.01, 0.0, 0.1, 0.25, std::nan("")}), InvalidInput);
}

TEST(PosePrediction, RefusesUnusableSettings) {
  EXPECT_THROW(PosePrediction({-0.01, 0.0, 0.1, 0.25}), InvalidInput);
  EXPECT_THROW(PosePrediction({0.01, std::nan(""), 0.1, 0.25}), InvalidInput);
  EXPECT_THROW(PosePrediction({0.01, 0.0, INFINITY, 0.25}), InvalidInput);
  EXPECT_THROW(PosePrediction({0.01, 0.0, 0.1, -1.0}), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::tracking
