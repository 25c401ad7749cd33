// The One Euro filter against its closed form, and its two promises: steady when slow, prompt when fast.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/errors.h"
#include "tracking/one_euro_filter.h"

namespace scanpaint::tracking {
namespace {

constexpr double kRate = 120.0;

TEST(OneEuro, AlphaIsTheFirstOrderLowPassFactor) {
  // tau = 1 / (2 pi fc); alpha = dt / (dt + tau).
  const double fc = 2.0, dt = 0.01, tau = 1.0 / (2 * std::numbers::pi * fc);
  EXPECT_NEAR(one_euro_alpha(fc, dt), dt / (dt + tau), 1e-15);
}

TEST(OneEuro, WithZeroBetaItIsExponentialSmoothing) {
  OneEuroScalar f(1.5, 0.0, 1.0);
  const double alpha = one_euro_alpha(1.5, 1 / kRate);
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 1);
  double expected = 0;
  for (int i = 0; i < 500; ++i) {
    const double x = g(rng);
    expected = i == 0 ? x : expected + alpha * (x - expected);
    EXPECT_NEAR(f.filter(x, i / kRate), expected, 1e-12);
  }
}

TEST(OneEuro, DisabledPassesSamplesThrough) {
  OneEuroPoseFilter f;  // off by default
  PoseSample s;
  s.position = {1, 2, 3};
  s.t_s = 0.5;
  const PoseSample out = f.filter(s);
  EXPECT_EQ(out.position, s.position);
  EXPECT_EQ(out.status, 0u);
}

std::vector<PoseSample> noisy_track(double speed_in_s, std::uint32_t seed, std::vector<Eigen::Vector3d>& truth) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 0.03);
  std::vector<PoseSample> samples;
  for (int i = 0; i < 600; ++i) {
    const double t = i / kRate;
    truth.emplace_back(speed_in_s * t, 0, 0);
    PoseSample s;
    s.t_s = t;
    s.position = truth.back() + Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * g(rng), Eigen::Vector3d::UnitY()));
    samples.push_back(s);
  }
  return samples;
}

double rms_error(const std::vector<PoseSample>& samples, const std::vector<Eigen::Vector3d>& truth, OneEuroPoseFilter* f) {
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const PoseSample out = f ? f->filter(samples[i]) : samples[i];
    if (i < 120) continue;  // let the filter settle
    sum += (out.position - truth[i]).squaredNorm();
    ++n;
  }
  return std::sqrt(sum / n);
}

TEST(OneEuro, SteadiesAStillStylus) {
  std::vector<Eigen::Vector3d> truth;
  const auto samples = noisy_track(0.0, 2, truth);
  OneEuroConfig c;
  c.enabled = true;
  OneEuroPoseFilter f(c);
  const double raw = rms_error(samples, truth, nullptr);
  const double filtered = rms_error(samples, truth, &f);
  EXPECT_LT(filtered, raw / 3);
}

TEST(OneEuro, BetaCutsTheLagOfAFastStroke) {
  std::vector<Eigen::Vector3d> truth;
  const auto samples = noisy_track(20.0, 3, truth);  // 20 in/s
  OneEuroConfig slow;
  slow.enabled = true;
  slow.position_beta = 0;
  OneEuroConfig adaptive = slow;
  adaptive.position_beta = 0.5;
  OneEuroPoseFilter f_slow(slow), f_adaptive(adaptive);
  const double lagging = rms_error(samples, truth, &f_slow);
  const double prompt = rms_error(samples, truth, &f_adaptive);
  // Fixed 1 Hz cutoff at 20 in/s lags by v * tau = 3.2 in; beta raises the cutoff about tenfold.
  EXPECT_GT(lagging, 2.0);
  EXPECT_LT(prompt, lagging / 5);
}

TEST(OneEuro, OrientationConvergesAndStationsAreSeparate) {
  OneEuroConfig c;
  c.enabled = true;
  OneEuroPoseFilter f(c);
  const Eigen::Quaterniond target(Eigen::AngleAxisd(1.0, Eigen::Vector3d(0, 0, 1)));
  PoseSample a;
  a.station = 1;
  PoseSample b;
  b.station = 2;
  b.position = {100, 0, 0};
  PoseSample out;
  for (int i = 0; i < 1200; ++i) {
    a.t_s = b.t_s = i / kRate;
    a.orientation = i == 0 ? Eigen::Quaterniond::Identity() : target;
    out = f.filter(a);
    EXPECT_EQ(f.filter(b).position, b.position);
  }
  EXPECT_LT(out.orientation.angularDistance(target), 1e-3);
  EXPECT_NE(out.status & pose_status::kFiltered, 0u);
}

TEST(OneEuro, RestartsAfterAGap) {
  OneEuroConfig c;
  c.enabled = true;
  OneEuroPoseFilter f(c);
  PoseSample s;
  for (int i = 0; i < 10; ++i) {
    s.t_s = i / kRate;
    f.filter(s);
  }
  s.t_s = 5.0;
  s.position = {7, 7, 7};
  EXPECT_EQ(f.filter(s).position, s.position);
}

TEST(OneEuro, RejectsBadConfigurations) {
  OneEuroConfig c;
  c.position_min_cutoff_hz = 0;
  EXPECT_THROW(OneEuroPoseFilter{c}, InvalidInput);
  c = {};
  c.rotation_beta = -1;
  EXPECT_THROW(OneEuroPoseFilter{c}, InvalidInput);
}

}  // namespace
}  // namespace scanpaint::tracking
