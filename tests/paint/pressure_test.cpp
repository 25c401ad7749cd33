// Brush dynamics: the tip force of each pose shapes the brush's size and alpha (Brush::pressure), checked on a
// flat grid against the distances and the compositing rule written out here; BRUSH.json's "pressure" key;
// force reaching the brush pose only from samples that carry a reading.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "paint/brush_file.h"
#include "paint/canvas.h"
#include "paint/filter.h"
#include "paint/live_path.h"
#include "paint_fixtures.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

using ::testing::HasSubstr;
using test::kWhite;

constexpr Rgba8 kBlue{0, 0, 255, 255};

Mesh white_grid() {
  Mesh m = scanpaint::test::grid_plane(80, 80, 0.05f, Vec3f(-2.0f, -2.0f, 0.0f));
  m.colors.assign(m.vertex_count(), kWhite);
  return m;
}

Brush pressure_brush(float radius) {
  Brush b;
  b.shape.kind = BrushShapeKind::sphere;
  b.shape.radius = radius;
  b.filter.kind = FilterKind::blend;
  b.filter.alpha = 0.9f;
  b.source = std::make_shared<SolidColor>(kBlue);
  Pressure p;
  p.radius = PressureRange{0.25f, 1.0f};
  p.alpha = PressureRange{0.2f, 1.0f};
  p.gamma = 2.0f;
  b.pressure = p;
  return b;
}

// The stylus straight above the origin, pointing down at the grid, its tip on it.
BrushPose pose_at(const Vec3f& tip, float force) {
  BrushPose pose = BrushPose::pointing(tip, Vec3f(0, 0, -1));
  pose.force = force;
  return pose;
}

TEST(Pressure, ForceSetsTheRadiusAndAlphaOfEachSample) {
  const float radius = 0.8f;
  for (const float force : {0.0f, 0.3f, 0.55f, 1.0f}) {
    Mesh mesh = white_grid();
    Canvas canvas(mesh, pressure_brush(radius));
    canvas.paint(pose_at(Vec3f(0.01f, -0.02f, 0.0f), force));
    canvas.end_stroke();
    // Written out: response = force^2; size factor in steps of 1/64; alpha 0.2 + 0.8 · response.
    const double response = static_cast<double>(force) * force;
    const double factor = std::max(1.0, std::round((0.25 + 0.75 * response) * 64.0)) / 64.0;
    const double alpha = 0.2 + 0.8 * response;
    const double reach = radius * factor;
    std::size_t painted = 0;
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      const double d = (mesh.positions[v].cast<double>() - Eigen::Vector3d(0.01, -0.02, 0.0)).norm();
      if (std::abs(d - reach) < 1e-4) continue;  // on the boundary: either answer is right in float
      const Rgba8 expected = d < reach ? composite(kWhite, kBlue, static_cast<float>(alpha)) : kWhite;
      EXPECT_EQ(mesh.colors[v], expected) << "force " << force << " vertex " << v << " at " << d;
      painted += d < reach ? 1 : 0;
    }
    EXPECT_GT(painted, 10u);
  }
}

TEST(Pressure, PosesWithoutAForceReadingPaintTheBrushAsSet) {
  Mesh mesh = white_grid();
  Canvas canvas(mesh, pressure_brush(0.5f));
  canvas.paint(pose_at(Vec3f::Zero(), -1.0f));
  canvas.end_stroke();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const double d = mesh.positions[v].cast<double>().norm();
    if (std::abs(d - 0.5) < 1e-4) continue;
    EXPECT_EQ(mesh.colors[v], d < 0.5 ? composite(kWhite, kBlue, 0.9f) : kWhite) << v;
  }
  // And a brush without pressure ignores the force.
  Mesh plain_mesh = white_grid();
  Brush plain = pressure_brush(0.5f);
  plain.pressure.reset();
  Canvas plain_canvas(plain_mesh, plain);
  plain_canvas.paint(pose_at(Vec3f::Zero(), 0.0f));
  plain_canvas.end_stroke();
  EXPECT_EQ(plain_mesh.colors, mesh.colors);
}

TEST(Pressure, AStrokeOfChangingForceIsOneStrokeAndOneUndo) {
  Mesh mesh = white_grid();
  const std::vector<Rgba8> before = mesh.colors;
  Canvas canvas(mesh, pressure_brush(0.4f));
  // Along x from -1.2 to 1.2 with the force rising: the painted band widens with the size.
  for (int i = 0; i <= 48; ++i) {
    const float x = -1.2f + 0.05f * static_cast<float>(i);
    canvas.paint(pose_at(Vec3f(x, 0.0f, 0.0f), static_cast<float>(i) / 48.0f));
  }
  canvas.end_stroke();
  // The width painted at x: every vertex on the line x = const with |y| < the reach of the nearest sample.
  auto painted_half_width = [&](float x) {
    double widest = 0;
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
      if (std::abs(mesh.positions[v].x() - x) < 1e-4f && mesh.colors[v] != kWhite)
        widest = std::max(widest, std::abs(static_cast<double>(mesh.positions[v].y())));
    return widest;
  };
  EXPECT_LT(painted_half_width(-1.0f), 0.2);
  EXPECT_GT(painted_half_width(1.0f), 0.3);
  ASSERT_TRUE(canvas.can_undo());
  canvas.undo();
  EXPECT_EQ(mesh.colors, before) << "one undo takes the whole stroke back";
  EXPECT_FALSE(canvas.can_undo());
}

TEST(Pressure, BrushPosesCarryTheForceOfSamplesWithAReading) {
  tracking::PoseSample s;
  s.position = {1, 2, 3};
  s.force = 0.75f;
  const Similarity identity;
  EXPECT_LT(brush_pose(s, identity)->force, 0.0f) << "no kForce bit: no reading";
  s.status |= tracking::pose_status::kForce;
  EXPECT_EQ(brush_pose(s, identity)->force, 0.75f);
}

TEST(Pressure, BrushJsonReadsWritesAndChecksIt) {
  const Brush b = parse_brush_json(R"({"radius": 2, "pressure": {"radius": [0.3, 1], "alpha": [0, 0.8], "curve": "soft"}})",
                                   "BRUSH.json", 1.0f);
  ASSERT_TRUE(b.pressure);
  EXPECT_EQ(b.pressure->radius->min, 0.3f);
  EXPECT_EQ(b.pressure->radius->max, 1.0f);
  EXPECT_EQ(b.pressure->alpha->min, 0.0f);
  EXPECT_EQ(b.pressure->alpha->max, 0.8f);
  EXPECT_EQ(b.pressure->gamma, 0.5f);
  EXPECT_FLOAT_EQ(b.pressure->response(0.25f), 0.5f);
  const Brush back = parse_brush_json(brush_to_json(b), "BRUSH.json", 1.0f);
  ASSERT_TRUE(back.pressure);
  EXPECT_EQ(back.pressure->radius->min, 0.3f);
  EXPECT_EQ(back.pressure->alpha->max, 0.8f);
  EXPECT_EQ(back.pressure->gamma, 0.5f);
  EXPECT_FALSE(parse_brush_json("{}", "BRUSH.json", 1.0f).pressure);

  auto error_of = [](std::string_view text) -> std::string {
    try {
      parse_brush_json(text, "BRUSH.json", 1.0f);
    } catch (const IoError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_THAT(error_of(R"({"pressure": 1})"), HasSubstr("key \"pressure\": must be an object"));
  EXPECT_THAT(error_of(R"({"pressure": {}})"), HasSubstr("needs \"radius\" or \"alpha\""));
  EXPECT_THAT(error_of(R"({"pressure": {"radius": [0, 1]}})"), HasSubstr("key \"pressure.radius\": values must be in (0, 16]"));
  EXPECT_THAT(error_of(R"({"pressure": {"radius": [1]}})"), HasSubstr("key \"pressure.radius\": must be [min, max]"));
  EXPECT_THAT(error_of(R"({"pressure": {"alpha": [0.5, 1.5]}})"), HasSubstr("key \"pressure.alpha\": values must be in [0, 1]"));
  EXPECT_THAT(error_of(R"({"pressure": {"alpha": [0, 1], "curve": "hard"}})"), HasSubstr("pressure.curve"));
  EXPECT_THAT(error_of(R"({"pressure": {"alpha": [0, 1], "curve": "soft", "gamma": 2}})"), HasSubstr("not both"));
  EXPECT_THAT(error_of(R"({"pressure": {"alpha": [0, 1], "gamma": -1}})"), HasSubstr("key \"pressure.gamma\": must be positive"));
  EXPECT_THAT(error_of(R"({"pressure": {"alpha": [0, 1], "size": 2}})"), HasSubstr("key \"pressure.size\": unknown key"));
}

TEST(Pressure, ValidateBrushRefusesUnusableDynamics) {
  Brush b = pressure_brush(0.5f);
  b.pressure->gamma = 0.0f;
  EXPECT_THROW(validate_brush(b), InvalidInput);
  b = pressure_brush(0.5f);
  b.pressure->radius->max = std::nanf("");
  EXPECT_THROW(validate_brush(b), InvalidInput);
  b = pressure_brush(0.5f);
  b.pressure->alpha->min = -0.5f;
  EXPECT_THROW(validate_brush(b), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::paint
