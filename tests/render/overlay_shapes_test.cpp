#include "render/overlay_shapes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scanpaint::render {
namespace {

TEST(OverlayShapes, WireSphereLiesOnTheSphere) {
  Overlay o;
  const Vec3f c(1, 2, 3);
  add_wire_sphere(o, c, 0.5f, {}, 16);
  ASSERT_EQ(o.lines.size(), 3u * 16 * 2);
  for (const auto& v : o.lines) EXPECT_NEAR((v.position - c).norm(), 0.5f, 1e-5f);
}

TEST(OverlayShapes, CylinderAndConeStayInsideTheirVolumes) {
  Overlay o;
  const Vec3f base(0, 0, 0), axis = Vec3f(1, 1, 0).normalized();
  add_wire_cylinder(o, base, axis, 0.2f, 2.0f, {}, 12);
  for (const auto& v : o.lines) {
    const float along = (v.position - base).dot(axis);
    const float radial = ((v.position - base) - along * axis).norm();
    EXPECT_GE(along, -1e-5f);
    EXPECT_LE(along, 2.0f + 1e-5f);
    EXPECT_NEAR(radial, 0.2f, 1e-5f);
  }
  o.clear();
  add_wire_cone(o, base, axis, 0.3f, 1.0f, {}, 12);
  for (const auto& v : o.lines) {
    const float along = (v.position - base).dot(axis);
    const float radial = ((v.position - base) - along * axis).norm();
    EXPECT_LE(radial, along * std::tan(0.3f) + 1e-5f);
  }
}

TEST(OverlayShapes, CrossAndStylus) {
  Overlay o;
  add_cross(o, Vec3f(1, 1, 1), 0.2f, {});
  ASSERT_EQ(o.lines.size(), 6u);
  EXPECT_NEAR((o.lines[0].position - o.lines[1].position).norm(), 0.2f, 1e-6f);
  o.clear();
  add_stylus(o, Vec3f::Zero(), Vec3f::UnitX(), 2.0f, {});
  // The first segment runs from the tip back against the direction.
  EXPECT_NEAR((o.lines[1].position - Vec3f(-2, 0, 0)).norm(), 0, 1e-6f);
}

}  // namespace
}  // namespace scanpaint::render
