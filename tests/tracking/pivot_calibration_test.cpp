// Pivot calibration recovers a known tip offset from poses built in the test (with the tracker's noise).

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "core/errors.h"
#include "tracking/pivot_calibration.h"

namespace scanpaint::tracking {
namespace {

constexpr double kHalfMillimetreIn = 0.5 / 25.4;

// Poses of a stylus whose tip (offset in the sensor frame) rests at pivot, swung within max_deg of a base
// attitude about random axes, measured with Gaussian noise.
std::vector<PoseSample> pivot_poses(const Eigen::Vector3d& offset, const Eigen::Vector3d& pivot, std::size_t n,
                                    double max_deg, double noise_in, double noise_deg, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double d = std::numbers::pi / 180;
  const Eigen::Quaterniond base(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  std::vector<PoseSample> poses;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Quaterniond r = Eigen::Quaterniond(Eigen::AngleAxisd(max_deg * d * u(rng), axis)) * base;
    PoseSample s;
    s.position = pivot - r * offset + noise_in * Eigen::Vector3d(g(rng), g(rng), g(rng));
    const Eigen::Vector3d spin = noise_deg * d * Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.orientation = spin.norm() > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(spin.norm(), spin.normalized())) * r : r;
    s.t_s = static_cast<double>(i) / 120;
    poses.push_back(s);
  }
  return poses;
}

TEST(PivotCalibration, ExactPosesGiveTheExactOffset) {
  const Eigen::Vector3d offset(5.1, -0.3, 0.2), pivot(10, -4, 7);
  const auto r = calibrate_pivot(pivot_poses(offset, pivot, 50, 30, 0, 0, 1));
  EXPECT_LT((r.tip_offset - offset).norm(), 1e-9);
  EXPECT_LT((r.pivot - pivot).norm(), 1e-9);
  EXPECT_LT(r.rms, 1e-9);
  EXPECT_EQ(r.used, 50u);
  EXPECT_GT(r.rotation_span_deg, 30.0);
}

TEST(PivotCalibration, RecoversTheOffsetWithinHalfAMillimetreUnderFastrakNoise) {
  const Eigen::Vector3d offset(4.2, 0.35, -0.15), pivot(14, 3, -6);
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const auto r = calibrate_pivot(pivot_poses(offset, pivot, 600, 30, 0.03, 0.15, seed));
    EXPECT_LT((r.tip_offset - offset).norm(), kHalfMillimetreIn) << "seed " << seed;
    EXPECT_LT((r.pivot - pivot).norm(), kHalfMillimetreIn) << "seed " << seed;
    // Residual: position noise plus orientation noise times the 4.2 in lever, about sqrt(3) * 0.033 in.
    EXPECT_NEAR(r.rms, std::sqrt(3.0) * 0.033, 0.015) << "seed " << seed;
  }
}

TEST(PivotCalibration, TrimsPosesWhereTheTipSlipped) {
  const Eigen::Vector3d offset(4.2, 0.35, -0.15), pivot(14, 3, -6);
  auto poses = pivot_poses(offset, pivot, 400, 30, 0.03, 0.15, 8);
  for (std::size_t i = 0; i < poses.size(); i += 10) poses[i].position += Eigen::Vector3d(0.8, -0.5, 0.6);
  const auto trimmed = calibrate_pivot(poses);
  EXPECT_LT((trimmed.tip_offset - offset).norm(), kHalfMillimetreIn);
  EXPECT_LE(trimmed.used, 360u);
  PivotOptions keep_all;
  keep_all.max_trim_rounds = 0;
  const auto untrimmed = calibrate_pivot(poses, keep_all);
  EXPECT_EQ(untrimmed.used, 400u);
  EXPECT_GT(untrimmed.rms, 2 * trimmed.rms);
}

TEST(PivotCalibration, RefusesPosesThatDoNotDetermineTheTip) {
  const Eigen::Vector3d offset(4, 0, 0), pivot(0, 0, 0);
  EXPECT_THROW(calibrate_pivot(pivot_poses(offset, pivot, 3, 30, 0, 0, 1)), InvalidInput);
  EXPECT_THROW(calibrate_pivot(pivot_poses(offset, pivot, 100, 4, 0, 0, 1)), InvalidInput);
  // Rotations about one axis only: the offset along that axis is not determined.
  std::vector<PoseSample> one_axis;
  for (int i = 0; i < 60; ++i) {
    PoseSample s;
    s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.02 * i, Eigen::Vector3d::UnitZ()));
    s.position = pivot - s.orientation * offset;
    one_axis.push_back(s);
  }
  EXPECT_THROW(calibrate_pivot(one_axis), InvalidInput);
  auto with_nan = pivot_poses(offset, pivot, 50, 30, 0, 0, 1);
  with_nan[7].position.y() = std::nan("");
  EXPECT_THROW(calibrate_pivot(with_nan), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::tracking
