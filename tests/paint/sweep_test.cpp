#include "paint/sweep.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/errors.h"
#include "paint_fixtures.h"

namespace scanpaint::paint {
namespace {

using test::random_orientation;

using test::Vec3d;

bool in_any_box(const BrushSweep& sweep, const Vec3f& p) {
  for (const Aabb& b : sweep.covering_boxes())
    if ((p.array() >= b.min.array()).all() && (p.array() <= b.max.array()).all()) return true;
  return false;
}

TEST(BrushSweep, BallSweepsTheExactCapsule) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const SphereVolume ball(0.3f);
  for (int trial = 0; trial < 40; ++trial) {
    BrushPose from, to;
    from.tip = {u(rng), u(rng), u(rng)};
    to.tip = from.tip + 2.0f * Vec3f(u(rng), u(rng), u(rng));  // up to several radii apart
    from.orientation = random_orientation(rng);
    to.orientation = random_orientation(rng);
    const BrushSweep sweep(ball, from, to);
    EXPECT_EQ(sweep.substeps(), 0);
    for (int i = 0; i < 2000; ++i) {
      const Vec3f p = from.tip + (to.tip - from.tip) * (0.5f + 0.7f * u(rng)) + 0.5f * Vec3f(u(rng), u(rng), u(rng));
      double s = 0;
      const double d = test::segment_distance(test::to_d(p), test::to_d(from.tip), test::to_d(to.tip), &s);
      if (std::abs(d - 0.3) < 1e-5) continue;
      BrushSweep::Hit hit;
      const bool inside = sweep.contains(p, hit);
      ASSERT_EQ(inside, d <= 0.3);
      if (!inside) continue;
      EXPECT_TRUE(in_any_box(sweep, p));
      EXPECT_NEAR(hit.tip_distance, d, 1e-5);
      EXPECT_NEAR((sweep.tip_at(hit.s) - p).norm(), d, 1e-5);
    }
  }
}

// The continuous motion, computed independently in double precision.
BrushPose continuous_pose(const BrushPose& from, const BrushPose& to, double s) {
  BrushPose pose;
  pose.tip = (test::to_d(from.tip) + s * (test::to_d(to.tip) - test::to_d(from.tip))).cast<float>();
  pose.orientation = from.orientation.cast<double>().slerp(s, to.orientation.cast<double>()).cast<float>();
  return pose;
}

void expect_no_gaps(const BrushVolume& volume, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    BrushPose from, to;
    from.tip = {u(rng), u(rng), u(rng)};
    to.tip = from.tip + (trial % 3 == 0 ? 0.0f : 3.0f) * Vec3f(u(rng), u(rng), u(rng));  // some pure turns
    from.orientation = random_orientation(rng);
    to.orientation = random_orientation(rng);
    const BrushSweep sweep(volume, from, to);
    const double motion =
        (to.tip - from.tip).norm() + volume.reach() * from.orientation.angularDistance(to.orientation);
    EXPECT_GE(sweep.substeps(), std::ceil(motion / (0.1 * volume.size())) - 1e-9);
    EXPECT_LE(sweep.max_gap(), 0.1f * volume.size() * 1.0001f);
    int deep_points = 0;
    for (int i = 0; i < 3000; ++i) {
      // A point inside the brush somewhere along the continuous motion...
      const BrushPose pose = continuous_pose(from, to, unit(rng));
      const Aabb box = volume.bounds(pose);
      const Vec3f p =
          box.min + (box.max - box.min).cwiseProduct(0.5f * (Vec3f(u(rng), u(rng), u(rng)) + Vec3f::Ones()));
      const float sd = volume.signed_distance(p, pose);
      BrushSweep::Hit hit;
      const bool inside = sweep.contains(p, hit);
      // ...deeper than the gap bound is inside the sweep.
      if (sd <= -sweep.max_gap() * 1.001f) {
        ++deep_points;
        ASSERT_TRUE(inside) << "gap at trial " << trial << " point " << i;
      }
      if (!inside) continue;
      EXPECT_TRUE(in_any_box(sweep, p));
      // The governing pose contains the point, and no station containing it has a nearer tip.
      const BrushPose governing = sweep.pose_at(hit.s);
      EXPECT_LE(volume.signed_distance(p, governing), 1e-5f);
      EXPECT_NEAR((governing.tip - p).norm(), hit.tip_distance, 1e-5f);
      for (int k = 0; k <= sweep.substeps(); ++k) {
        const BrushPose station = sweep.pose_at(static_cast<float>(k) / static_cast<float>(sweep.substeps()));
        if (volume.signed_distance(p, station) < -1e-5f) {
          EXPECT_GE((station.tip - p).norm(), hit.tip_distance - 1e-5f);
        }
      }
    }
    EXPECT_GT(deep_points, 100);
  }
}

TEST(BrushSweep, CylinderSubstepsLeaveNoGapWiderThanATenth) { expect_no_gaps(CylinderVolume(0.2f, 0.9f), 12); }
TEST(BrushSweep, ConeSubstepsLeaveNoGapWiderThanATenth) { expect_no_gaps(ConeVolume(0.4f, 0.8f), 13); }

TEST(BrushSweep, DirectionAlongTheSweepIsTheSlerp) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const SphereVolume ball(1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    BrushPose from, to;
    from.orientation = random_orientation(rng);
    to.orientation = trial % 10 == 0 ? from.orientation : random_orientation(rng);
    if (trial % 10 == 1) to.orientation.coeffs() = -from.orientation.coeffs();  // same rotation, other sign
    const BrushSweep sweep(ball, from, to);
    for (int i = 0; i < 20; ++i) {
      const float s = unit(rng);
      const Vec3d expected = from.orientation.cast<double>().slerp(s, to.orientation.cast<double>()) * Vec3d::UnitX();
      EXPECT_NEAR((sweep.direction_at(s).cast<double>() - expected).norm(), 0.0, 2e-5);
      // The chord to the start direction is within that of the bound angle.
      EXPECT_LE((expected - from.direction().cast<double>()).norm(),
                2 * std::sin(std::min(3.2, static_cast<double>(sweep.direction_turn_bound())) / 2) + 1e-5);
    }
  }
}

TEST(BrushSweep, SinglePoseIsTheBrush) {
  std::mt19937 rng(15);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const ConeVolume cone(0.5f, 1.0f);
  BrushPose pose;
  pose.orientation = random_orientation(rng);
  const BrushSweep sweep(cone, pose, pose);
  EXPECT_EQ(sweep.substeps(), 0);
  for (int i = 0; i < 5000; ++i) {
    const Vec3f p(u(rng), u(rng), u(rng));
    const float sd = cone.signed_distance(p, pose);
    if (std::abs(sd) < 1e-6f) continue;
    BrushSweep::Hit hit;
    ASSERT_EQ(sweep.contains(p, hit), sd < 0);
  }
}

TEST(BrushSweep, RefusesAbsurdSweeps) {
  const CylinderVolume thin(1e-4f, 1e-4f);
  BrushPose from, to;
  to.tip = {1e3f, 0, 0};
  BrushSweep sweep;
  EXPECT_THROW(sweep.assign(thin, from, to), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::paint
