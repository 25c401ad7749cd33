#include "render/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>

#include "core/errors.h"

namespace scanpaint::render {
namespace {

TEST(OrbitCamera, EyeFollowsAzimuthAndElevation) {
  OrbitCamera c;
  c.target = Vec3f(1, 2, 3);
  c.distance = 2;
  EXPECT_NEAR((c.eye() - Vec3f(1, 2, 5)).norm(), 0, 1e-5f);
  c.azimuth_deg = 90;
  EXPECT_NEAR((c.eye() - Vec3f(3, 2, 3)).norm(), 0, 1e-5f);
  c.azimuth_deg = 0;
  c.elevation_deg = 30;
  EXPECT_NEAR((c.eye() - Vec3f(1, 2 + 2 * 0.5f, 3 + 2 * std::sqrt(3.0f) / 2)).norm(), 0, 1e-5f);
}

TEST(OrbitCamera, TargetProjectsToViewportCentre) {
  OrbitCamera c;
  c.target = Vec3f(0.3f, -1, 2);
  c.distance = 5;
  c.azimuth_deg = 37;
  c.elevation_deg = -20;
  const auto p = c.project(c.target, 640, 480);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), 320, 1e-3f);
  EXPECT_NEAR(p->y(), 240, 1e-3f);
}

TEST(OrbitCamera, PickRayPassesThroughProjectedPoint) {
  OrbitCamera c;
  c.distance = 4;
  c.azimuth_deg = 20;
  c.elevation_deg = 10;
  c.display_scale = 1.7f;
  const Vec3f point(0.4f, 0.2f, -0.3f);
  const auto px = c.project(point, 800, 600);
  ASSERT_TRUE(px);
  const Ray ray = c.pick_ray(px->x(), px->y(), 800, 600);
  EXPECT_NEAR(ray.direction.norm(), 1, 1e-5f);
  // Distance from the point to the ray line.
  const Vec3f d = point - ray.origin;
  const float off_line = (d - d.dot(ray.direction) * ray.direction).norm();
  EXPECT_LT(off_line, 1e-4f);
  EXPECT_GT(d.dot(ray.direction), 0);
}

TEST(OrbitCamera, ScreenAxesPointRightAndUp) {
  OrbitCamera c;
  c.distance = 3;
  const auto right = c.project(Vec3f(0.5f, 0, 0), 100, 100);
  const auto up = c.project(Vec3f(0, 0.5f, 0), 100, 100);
  ASSERT_TRUE(right && up);
  EXPECT_GT(right->x(), 50);
  EXPECT_LT(up->y(), 50);  // y grows downwards
}

TEST(OrbitCamera, DisplayScaleScalesAboutTheTarget) {
  OrbitCamera c;
  c.distance = 3;
  const float ppu = c.pixels_per_unit_at_target(600);
  // A point at the target's depth: its offset from the centre scales with display_scale.
  const auto p1 = c.project(Vec3f(0.1f, 0, 0), 600, 600);
  c.display_scale = 0.5f;
  const auto p2 = c.project(Vec3f(0.1f, 0, 0), 600, 600);
  ASSERT_TRUE(p1 && p2);
  EXPECT_NEAR(p1->x() - 300, 0.1f * ppu, 0.05f);
  EXPECT_NEAR(p2->x() - 300, 0.5f * (p1->x() - 300), 1e-2f);
  EXPECT_NEAR(c.pixels_per_unit_at_target(600), 0.5f * ppu, 1e-3f);
  c.display_scale = 0;
  EXPECT_THROW(c.model(), InvalidInput);
}

TEST(OrbitCamera, FrameFitsTheBoundingSphere) {
  Aabb box;
  box.extend(Vec3f(-1, -1, -1));
  box.extend(Vec3f(3, 1, 1));
  OrbitCamera c;
  c.frame(box);
  EXPECT_NEAR((c.target - Vec3f(1, 0, 0)).norm(), 0, 1e-6f);
  // Every corner is inside the viewport.
  for (int i = 0; i < 8; ++i) {
    const Vec3f corner((i & 1) ? 3 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    const auto p = c.project(corner, 400, 400);
    ASSERT_TRUE(p);
    EXPECT_GE(p->x(), 0);
    EXPECT_LE(p->x(), 400);
    EXPECT_GE(p->y(), 0);
    EXPECT_LE(p->y(), 400);
  }
}

TEST(OrbitCamera, OrbitPanZoom) {
  OrbitCamera c;
  c.distance = 2;
  c.orbit(10, 0);
  EXPECT_NEAR(c.azimuth_deg, -4, 1e-5f);
  c.orbit(0, 1000);
  EXPECT_FLOAT_EQ(c.elevation_deg, 89);
  c.elevation_deg = 0;
  c.azimuth_deg = 0;
  // Dragging right by one viewport height moves the scene right, i.e. the target left.
  const auto before = c.project(Vec3f::Zero(), 300, 300);
  c.pan(30, 0, 300);
  const auto after = c.project(Vec3f::Zero(), 300, 300);
  ASSERT_TRUE(before && after);
  EXPECT_NEAR(after->x() - before->x(), 30, 0.01f);
  c.zoom(8);
  EXPECT_NEAR(c.distance, 2 / std::exp(1.0f), 1e-5f);
}

TEST(UpAxis, NamesRoundTripAndEachIsARotationWithThatAxisUp) {
  const Vec3f expected_up[] = {Vec3f::UnitX(), -Vec3f::UnitX(), Vec3f::UnitY(),
                               -Vec3f::UnitY(), Vec3f::UnitZ(), -Vec3f::UnitZ()};
  for (std::size_t i = 0; i < std::size(kAllUpAxes); ++i) {
    const UpAxis axis = kAllUpAxes[i];
    EXPECT_EQ(parse_up_axis(up_axis_name(axis)), axis);
    const Eigen::Matrix3f m = mesh_from_y_up(axis);
    EXPECT_NEAR(m.determinant(), 1.0f, 1e-6f) << up_axis_name(axis);
    EXPECT_TRUE((m.transpose() * m).isIdentity(1e-6f)) << up_axis_name(axis);
    EXPECT_EQ(m.col(1), expected_up[i]) << up_axis_name(axis);
  }
  EXPECT_EQ(parse_up_axis("+Z"), UpAxis::pos_z);
  EXPECT_EQ(parse_up_axis("-X"), UpAxis::neg_x);
  EXPECT_FALSE(parse_up_axis("w"));
  EXPECT_FALSE(parse_up_axis(""));
  EXPECT_FALSE(parse_up_axis("--z"));
}

TEST(UpAxis, TheUpAxisPointsUpOnScreenFromEveryAzimuth) {
  for (const UpAxis axis : kAllUpAxes) {
    const Vec3f up = mesh_from_y_up(axis).col(1);
    for (const float azimuth : {0.0f, 70.0f, 200.0f}) {
      OrbitCamera c;
      c.up = axis;
      c.target = Vec3f(0.5f, -1, 2);
      c.distance = 4;
      c.azimuth_deg = azimuth;
      c.elevation_deg = 20;
      // The eye is raised along the up axis, and the view's up row is the axis seen from there.
      EXPECT_NEAR((c.eye() - c.target).normalized().dot(up), std::sin(20.0f * 3.14159265f / 180), 1e-5f);
      const Vec3f view_up = c.view().block<1, 3>(1, 0).transpose();
      EXPECT_GT(view_up.dot(up), 0.9f) << up_axis_name(axis);
      const auto above = c.project(c.target + 0.2f * up, 400, 300);
      ASSERT_TRUE(above);
      EXPECT_NEAR(above->x(), 200.0f, 1e-2f) << up_axis_name(axis) << " " << azimuth;
      EXPECT_LT(above->y(), 150.0f - 5.0f) << up_axis_name(axis) << " " << azimuth;
    }
  }
}

TEST(UpAxis, ZUpFrontViewLooksAlongPlusY) {
  OrbitCamera c;
  c.up = UpAxis::pos_z;
  c.distance = 2;
  EXPECT_NEAR((c.eye() - Vec3f(0, -2, 0)).norm(), 0, 1e-5f);
  c.azimuth_deg = 90;  // turns the eye towards +X, as with +Y up
  EXPECT_NEAR((c.eye() - Vec3f(2, 0, 0)).norm(), 0, 1e-5f);
}

}  // namespace
}  // namespace scanpaint::render
