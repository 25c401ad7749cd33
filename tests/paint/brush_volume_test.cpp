#include "paint/brush_volume.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "core/errors.h"
#include "paint_fixtures.h"

namespace scanpaint::paint {
namespace {

using test::random_orientation;

using test::Vec3d;
constexpr double kPi = std::numbers::pi;

// The point in the brush frame (x along the brush direction), by an explicit rotation matrix.
Vec3d local(const Vec3f& p, const BrushPose& pose) {
  const Eigen::Matrix3d r = pose.orientation.cast<double>().toRotationMatrix();
  return r.transpose() * (test::to_d(p) - test::to_d(pose.tip));
}

std::vector<Vec3d> cylinder_boundary(double radius, double length, double h) {
  std::vector<Vec3d> out;
  for (double x = -length / 2; x <= length / 2 + 1e-12; x += h)
    for (double phi = 0; phi < 2 * kPi; phi += h / radius)
      out.emplace_back(x, radius * std::cos(phi), radius * std::sin(phi));
  for (const double x : {-length / 2, length / 2})
    for (double y = -radius; y <= radius; y += h)
      for (double z = -radius; z <= radius; z += h)
        if (y * y + z * z <= radius * radius) out.emplace_back(x, y, z);
  return out;
}

std::vector<Vec3d> cone_boundary(double half_angle, double height, double h) {
  std::vector<Vec3d> out;
  const double base = height * std::tan(half_angle);
  // Along the slant, steps of h in slant length.
  const double slant_step = h * std::cos(half_angle);
  for (double x = 0; x <= height + 1e-12; x += slant_step) {
    const double r = x * std::tan(half_angle);
    if (r < h) {
      out.emplace_back(x, 0, 0);
      continue;
    }
    for (double phi = 0; phi < 2 * kPi; phi += h / r) out.emplace_back(x, r * std::cos(phi), r * std::sin(phi));
  }
  for (double y = -base; y <= base; y += h)
    for (double z = -base; z <= base; z += h)
      if (y * y + z * z <= base * base) out.emplace_back(height, y, z);
  return out;
}

Vec3f world(const Vec3d& local_point, const BrushPose& pose) {
  const Eigen::Matrix3d r = pose.orientation.cast<double>().toRotationMatrix();
  return (test::to_d(pose.tip) + r * local_point).cast<float>();
}

TEST(BrushVolume, SphereContainmentIsTheBall) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  const SphereVolume sphere(1.25f);
  EXPECT_EQ(sphere.ball_radius(), 1.25f);
  EXPECT_FLOAT_EQ(sphere.reach(), 1.25f);
  for (int i = 0; i < 5000; ++i) {
    BrushPose pose;
    pose.tip = {u(rng), u(rng), u(rng)};
    pose.orientation = random_orientation(rng);
    const Vec3f p(u(rng), u(rng), u(rng));
    const double d = (test::to_d(p) - test::to_d(pose.tip)).norm();
    EXPECT_NEAR(sphere.signed_distance(p, pose), d - 1.25, 1e-5);
    if (std::abs(d - 1.25) > 1e-4) {
      EXPECT_EQ(sphere.contains(p, pose), d <= 1.25);
    }
  }
}

TEST(BrushVolume, CylinderContainmentMatchesBruteForce) {
  std::mt19937 rng(2);
  const float radius = 0.3f, length = 1.1f;
  const CylinderVolume cylinder(radius, length);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int inside = 0, tested = 0;
  for (int i = 0; i < 20000; ++i) {
    BrushPose pose;
    pose.tip = {u(rng), u(rng), u(rng)};
    pose.orientation = random_orientation(rng);
    const Vec3f p = pose.tip + Vec3f(u(rng), u(rng), u(rng)) * 0.8f;
    const Vec3d l = local(p, pose);
    const double r = std::hypot(l.y(), l.z());
    if (std::abs(std::abs(l.x()) - length / 2) < 1e-4 || std::abs(r - radius) < 1e-4) continue;
    const bool expected = std::abs(l.x()) <= length / 2 && r <= radius;
    ASSERT_EQ(cylinder.contains(p, pose), expected) << "point " << i;
    inside += expected;
    ++tested;
  }
  EXPECT_GT(inside, tested / 20);  // the sample exercises both outcomes
  EXPECT_LT(inside, tested / 2);
}

TEST(BrushVolume, ConeContainmentMatchesBruteForce) {
  std::mt19937 rng(3);
  const double half_angle = 25.0 * kPi / 180.0, height = 0.9;
  const ConeVolume cone(static_cast<float>(half_angle), static_cast<float>(height));
  EXPECT_NEAR(cone.base_radius(), height * std::tan(half_angle), 1e-6);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int inside = 0, tested = 0;
  for (int i = 0; i < 20000; ++i) {
    BrushPose pose;
    pose.tip = {u(rng), u(rng), u(rng)};
    pose.orientation = random_orientation(rng);
    // Points around the cone's body, half a height ahead of the tip.
    const Vec3f p = pose.tip + 0.45f * pose.direction() + Vec3f(u(rng), u(rng), u(rng)) * 0.7f;
    const Vec3d l = local(p, pose);
    const double r = std::hypot(l.y(), l.z());
    const double slant = r * std::cos(half_angle) - l.x() * std::sin(half_angle);
    if (std::abs(l.x() - height) < 1e-4 || std::abs(slant) < 1e-4 || std::abs(l.x()) < 1e-4) continue;
    const bool expected = l.x() >= 0 && l.x() <= height && r <= l.x() * std::tan(half_angle);
    ASSERT_EQ(cone.contains(p, pose), expected) << "point " << i;
    inside += expected;
    ++tested;
  }
  EXPECT_GT(inside, tested / 20);
  EXPECT_LT(inside, tested / 2);
}

// The signed distances are exact: their magnitude is the distance to a dense sampling of the boundary, up
// to the sampling's spacing.
void expect_exact_distances(const BrushVolume& volume, const std::vector<Vec3d>& boundary_local, double spacing,
                            std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 300; ++i) {
    BrushPose pose;
    pose.tip = {u(rng), u(rng), u(rng)};
    pose.orientation = random_orientation(rng);
    const Eigen::Matrix3d r = pose.orientation.cast<double>().toRotationMatrix();
    const Vec3f p = pose.tip + 0.4f * pose.direction() + Vec3f(u(rng), u(rng), u(rng)) * 0.9f;
    const Vec3d pl = r.transpose() * (test::to_d(p) - test::to_d(pose.tip));
    double nearest = std::numeric_limits<double>::infinity();
    for (const Vec3d& b : boundary_local) nearest = std::min(nearest, (b - pl).norm());
    const double sd = volume.signed_distance(p, pose);
    EXPECT_LE(std::abs(sd), nearest + 1e-5) << "point " << i;
    EXPECT_GE(std::abs(sd), nearest - spacing) << "point " << i;
  }
}

TEST(BrushVolume, CylinderSignedDistanceIsEuclidean) {
  const double h = 0.01;
  expect_exact_distances(CylinderVolume(0.3f, 1.0f), cylinder_boundary(0.3, 1.0, h), h, 4);
}

TEST(BrushVolume, ConeSignedDistanceIsEuclidean) {
  const double h = 0.01, angle = 30.0 * kPi / 180.0;
  expect_exact_distances(ConeVolume(static_cast<float>(angle), 1.0f), cone_boundary(angle, 1.0, h), h, 5);
}

void expect_tight_bounds(const BrushVolume& volume, const std::vector<Vec3d>& boundary_local, double spacing,
                         std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 50; ++i) {
    BrushPose pose;
    pose.tip = {u(rng), u(rng), u(rng)};
    pose.orientation = random_orientation(rng);
    const Aabb box = volume.bounds(pose);
    Aabb seen;
    for (const Vec3d& b : boundary_local) {
      const Vec3f w = world(b, pose);
      seen.extend(w);
      ASSERT_TRUE((w.array() >= box.min.array() - 1e-5f).all() && (w.array() <= box.max.array() + 1e-5f).all());
      ASSERT_LE((w - pose.tip).norm(), volume.reach() + 1e-5f);
      const BrushVolume::AxialBall ball = volume.enclosing_ball();
      ASSERT_LE((w - pose.tip - ball.axial_offset * pose.direction()).norm(), ball.radius + 1e-5f);
    }
    EXPECT_LT((seen.min - box.min).cwiseAbs().maxCoeff(), 2 * spacing);
    EXPECT_LT((seen.max - box.max).cwiseAbs().maxCoeff(), 2 * spacing);
  }
}

TEST(BrushVolume, BoundsHoldTheVolumeTightly) {
  const double h = 0.01, angle = 35.0 * kPi / 180.0;
  expect_tight_bounds(CylinderVolume(0.25f, 0.8f), cylinder_boundary(0.25, 0.8, h), h, 6);
  expect_tight_bounds(ConeVolume(static_cast<float>(angle), 0.7f), cone_boundary(angle, 0.7, h), h, 7);
  const double wide = 60.0 * kPi / 180.0;  // base radius above the height: the other enclosing ball
  expect_tight_bounds(ConeVolume(static_cast<float>(wide), 0.5f), cone_boundary(wide, 0.5, h), h, 9);
  EXPECT_LT(ConeVolume(static_cast<float>(angle), 0.7f).enclosing_ball().radius,
            0.8f * ConeVolume(static_cast<float>(angle), 0.7f).reach());
  std::vector<Vec3d> ball;
  for (double theta = 0; theta <= kPi + 1e-12; theta += h / 0.5)
    for (double phi = 0; phi < 2 * kPi; phi += h / 0.5)
      ball.emplace_back(0.5 * std::cos(theta), 0.5 * std::sin(theta) * std::cos(phi),
                        0.5 * std::sin(theta) * std::sin(phi));
  expect_tight_bounds(SphereVolume(0.5f), ball, h, 8);
}

TEST(BrushVolume, SizesAndReach) {
  const CylinderVolume cylinder(0.5f, 3.0f);
  EXPECT_FLOAT_EQ(cylinder.size(), 1.0f);
  EXPECT_FLOAT_EQ(cylinder.reach(), std::hypot(0.5f, 1.5f));
  EXPECT_FALSE(cylinder.ball_radius());
  const ConeVolume cone(static_cast<float>(kPi / 4), 2.0f);
  EXPECT_NEAR(cone.reach(), 2.0f * std::sqrt(2.0f), 1e-5);
  EXPECT_NEAR(cone.size(), 2.0f, 1e-5);  // min(base diameter 4, height 2)
}

TEST(BrushVolume, FactoryBuildsEachShapeAndRejectsBadParameters) {
  BrushShape shape;
  shape.kind = BrushShapeKind::cylinder;
  shape.radius = 0.2f;
  shape.length = 0.6f;
  EXPECT_NE(dynamic_cast<CylinderVolume*>(make_brush_volume(shape).get()), nullptr);
  shape.kind = BrushShapeKind::cone;
  EXPECT_NE(dynamic_cast<ConeVolume*>(make_brush_volume(shape).get()), nullptr);
  shape.kind = BrushShapeKind::sphere;
  EXPECT_NE(dynamic_cast<SphereVolume*>(make_brush_volume(shape).get()), nullptr);

  BrushShape bad;
  bad.radius = -1;
  EXPECT_THROW(make_brush_volume(bad), InvalidInput);
  bad.radius = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(make_brush_volume(bad), InvalidInput);
  bad = {};
  bad.kind = BrushShapeKind::cylinder;
  bad.length = 0;
  EXPECT_THROW(make_brush_volume(bad), InvalidInput);
  bad = {};
  bad.kind = BrushShapeKind::cone;
  bad.angle_deg = 90;
  EXPECT_THROW(make_brush_volume(bad), InvalidInput);
  bad.angle_deg = 0;
  EXPECT_THROW(make_brush_volume(bad), InvalidInput);
  bad.angle_deg = 30;
  bad.height = std::numeric_limits<float>::infinity();
  EXPECT_THROW(make_brush_volume(bad), InvalidInput);
}

TEST(BrushPose, PointingAndValidation) {
  const BrushPose pose = BrushPose::pointing({1, 2, 3}, {0, 0, -2});
  EXPECT_NEAR((pose.direction() - Vec3f(0, 0, -1)).norm(), 0.0f, 1e-6f);
  const BrushPose back = BrushPose::pointing({0, 0, 0}, {-1, 0, 0});  // opposite to +X
  EXPECT_NEAR((back.direction() - Vec3f(-1, 0, 0)).norm(), 0.0f, 1e-6f);
  EXPECT_THROW(BrushPose::pointing({0, 0, 0}, {0, 0, 0}), InvalidInput);
  EXPECT_THROW(BrushPose::pointing({std::nanf(""), 0, 0}, {1, 0, 0}), InvalidInput);
  BrushPose unnormalized;
  unnormalized.orientation.coeffs() << 0, 0, 0, 2;
  EXPECT_THROW(validate_pose(unnormalized, "pose"), InvalidInput);
  EXPECT_NO_THROW(validate_pose(pose, "pose"));
}

}  // namespace
}  // namespace scanpaint::paint
