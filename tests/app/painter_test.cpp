// The painter's application logic on the null renderer: no window, no GL.
#include "app/painter.h"

#include <gtest/gtest.h>

#include <fstream>

#include "support/grid_scene.h"
#include "io/mesh_io.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

using test::facing_grid;
using test::kRed;
using test::kWhite;

// A 2 x 2 grid in z = 0 facing the camera, which looks down -z from +z (azimuth 0, elevation 0).

class PainterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    painter_.document().session_options.journal.sync = false;
    painter_.view().set_viewport(kSize, kSize);
    ASSERT_TRUE(painter_.document().set_mesh(facing_grid(), dir_ / "grid.ply"));
    painter_.view().camera.elevation_deg = 0;
    painter_.view().camera.azimuth_deg = 0;
    paint::Brush brush = painter_.brushes().brush();
    brush.shape.radius = 0.1f;
    brush.source = std::make_shared<paint::SolidColor>(kRed);
    ASSERT_TRUE(painter_.brushes().set_brush(brush));
    painter_.draw_frame();
  }

  // Where the ray through pixel (x, y) meets the plane z = 0, solved directly.
  Vec3f plane_hit(float x, float y) const {
    const render::Ray ray = painter_.view().camera.pick_ray(x, y, kSize, kSize);
    const float t = -ray.origin.z() / ray.direction.z();
    return ray.origin + t * ray.direction;
  }

  void drag(float x0, float y0, float x1, float y1, int steps) {
    painter_.tools().mouse_move(x0, y0);
    painter_.tools().mouse_button(MouseButton::left, true, x0, y0, 0);
    for (int i = 1; i <= steps; ++i) {
      const float s = static_cast<float>(i) / static_cast<float>(steps);
      painter_.tools().mouse_move(x0 + s * (x1 - x0), y0 + s * (y1 - y0));
    }
    painter_.tools().mouse_button(MouseButton::left, false, x1, y1, 0);
  }

  static float distance_to_segment(const Vec3f& p, const Vec3f& a, const Vec3f& b) {
    const Vec3f ab = b - a;
    const float t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0f, 1.0f);
    return (p - (a + t * ab)).norm();
  }

  static constexpr int kSize = 300;
  test::TempDir dir_;
  render::NullRenderer renderer_;
  Painter painter_{renderer_};
};

TEST_F(PainterTest, MouseStrokePaintsAlongTheCursorAndNowhereElse) {
  drag(100, 150, 200, 170, 12);
  const Vec3f a = plane_hit(100, 150), b = plane_hit(200, 170);
  const Mesh& mesh = painter_.document().mesh();
  std::size_t painted = 0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const float d = distance_to_segment(mesh.positions[v], a, b);
    if (d < 0.09f) {
      EXPECT_EQ(mesh.colors[v], kRed) << "vertex " << v << " at " << d << " from the stroke";
    }
    if (d > 0.11f) {
      EXPECT_EQ(mesh.colors[v], kWhite) << "vertex " << v << " at " << d << " from the stroke";
    }
    painted += mesh.colors[v] == kRed;
  }
  EXPECT_GT(painted, 100u);
  EXPECT_TRUE(painter_.document().modified());
  EXPECT_TRUE(painter_.document().can_undo());
}

TEST_F(PainterTest, OneUploadPerFrameProportionalToTheTouchedVertices) {
  renderer_.clear_log();
  // Several samples, then one frame.
  drag(140, 150, 160, 150, 5);
  std::size_t red = 0;
  for (const Rgba8& c : painter_.document().mesh().colors) red += c == kRed;
  const FrameStats& stats = painter_.draw_frame();
  EXPECT_FALSE(stats.upload.full);
  EXPECT_EQ(stats.samples_painted, 6u);
  ASSERT_EQ(renderer_.range_uploads().size(), 1u);
  EXPECT_EQ(stats.upload.vertices_touched, red);
  // Colour and coefficients: 6 bytes per vertex, plus at most the short gaps merged between rows.
  EXPECT_GE(stats.upload.bytes, red * 6);
  EXPECT_LE(stats.upload.bytes, (red + 8 * stats.upload.ranges) * 6);
  EXPECT_LT(stats.upload.bytes, render::full_upload_bytes(painter_.document().mesh()) / 20);
  // Nothing changed since: nothing goes up.
  EXPECT_EQ(painter_.draw_frame().upload.bytes, 0u);
}

TEST_F(PainterTest, UndoAndRedoByKeys) {
  drag(120, 150, 180, 150, 6);
  const std::vector<Rgba8> painted = painter_.document().mesh().colors;
  painter_.tools().key(Key::z, modifier::kControl);
  for (const Rgba8& c : painter_.document().mesh().colors) ASSERT_EQ(c, kWhite);
  const FrameStats& after_undo = painter_.draw_frame();
  EXPECT_GT(after_undo.upload.bytes, 0u);
  painter_.tools().key(Key::z, modifier::kControl | modifier::kShift);
  EXPECT_EQ(painter_.document().mesh().colors, painted);
  painter_.tools().key(Key::z, modifier::kControl);
  painter_.tools().key(Key::y, modifier::kControl);
  EXPECT_EQ(painter_.document().mesh().colors, painted);
  EXPECT_FALSE(painter_.document().redo());
}

TEST_F(PainterTest, StrokeLeavingTheMeshEndsThere) {
  // From the middle to far outside the grid and back in elsewhere: two strokes, no paint through the air.
  painter_.tools().mouse_move(150, 150);
  painter_.tools().mouse_button(MouseButton::left, true, 150, 150, 0);
  painter_.tools().mouse_move(150, 5);  // above the grid: no hit
  painter_.tools().mouse_move(230, 150);
  painter_.tools().mouse_button(MouseButton::left, false, 230, 150, 0);
  const Vec3f between = plane_hit(190, 150);
  const Mesh& mesh = painter_.document().mesh();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    if ((mesh.positions[v] - between).norm() < 0.05f) {
      EXPECT_EQ(mesh.colors[v], kWhite);
    }
  EXPECT_EQ(painter_.document().undo_depth(), 2u);
}

TEST_F(PainterTest, ExportAsPlyAndGlbKeepsTheColours) {
  drag(130, 150, 170, 150, 4);
  for (const char* name : {"out.ply", "out.glb"}) {
    ASSERT_TRUE(painter_.document().export_mesh(dir_ / name)) << name;
    const Mesh back = io::read_mesh(dir_ / name);
    EXPECT_EQ(back.colors, painter_.document().mesh().colors) << name;
  }
  EXPECT_TRUE(painter_.document().modified()) << "an export is not a save of the project";
  // The print formats too (their contents are checked in tests/io/print_formats_test.cpp).
  for (const char* name : {"out.3mf", "out.wrl", "out.stl"}) {
    ASSERT_TRUE(painter_.document().export_mesh(dir_ / name)) << name;
    EXPECT_GT(std::filesystem::file_size(dir_ / name), 84u) << name;
    EXPECT_NE(painter_.messages().messages().back().text.find("for printing"), std::string::npos) << name;
  }
  EXPECT_FALSE(painter_.document().export_mesh(dir_ / "out.obj"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out.obj"));
  ASSERT_NE(painter_.messages().last_error(), nullptr);
  EXPECT_NE(painter_.messages().last_error()->text.find(".ply or .glb"), std::string::npos);
  EXPECT_FALSE(painter_.document().export_mesh(dir_ / "missing" / "x.ply"));
  EXPECT_EQ(painter_.document().default_export_path(), dir_ / "grid.ply");
}

TEST_F(PainterTest, AnObjOpensAsAProjectBesideIt) {
  io::write_mesh(facing_grid(), dir_ / "scan.obj");
  ASSERT_TRUE(painter_.document().open(dir_ / "scan.obj"));
  EXPECT_EQ(painter_.document().path(), dir_ / "scan.scanpaint");
  EXPECT_TRUE(std::filesystem::exists(dir_ / "scan.scanpaint"));
  EXPECT_EQ(painter_.document().default_export_path(), dir_ / "scan.ply");
  ASSERT_TRUE(painter_.document().export_mesh(painter_.document().default_export_path()));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "scan.ply"));
}

TEST_F(PainterTest, OpenErrorsAreMessagesAndKeepTheDocument) {
  const std::size_t vertices = painter_.document().mesh().vertex_count();
  EXPECT_FALSE(painter_.document().open(dir_ / "nope.ply"));
  ASSERT_NE(painter_.messages().last_error(), nullptr);
  EXPECT_NE(painter_.messages().last_error()->text.find("nope.ply"), std::string::npos);
  std::ofstream(dir_ / "bad.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n";
  EXPECT_FALSE(painter_.document().open(dir_ / "bad.ply"));
  EXPECT_EQ(painter_.document().mesh().vertex_count(), vertices);
  // A mesh with no triangles cannot be painted.
  Mesh points;
  points.positions = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_FALSE(painter_.document().set_mesh(points, "points.ply"));
  // Dropping a file opens it.
  io::write_mesh(test::icosphere(2), dir_ / "ball.ply");
  const std::vector<std::filesystem::path> dropped = {dir_ / "ball.ply"};
  EXPECT_TRUE(painter_.document().drop_files(dropped));
  EXPECT_EQ(painter_.document().mesh().vertex_count(), test::icosphere(2).vertex_count());
  // A new mesh is sent whole.
  EXPECT_TRUE(painter_.draw_frame().upload.full);
}

TEST_F(PainterTest, BrushKeysAndBadBrushes) {
  const float r = painter_.brushes().brush().shape.radius;
  painter_.tools().key(Key::right_bracket, 0);
  EXPECT_FLOAT_EQ(painter_.brushes().brush().shape.radius, r * 1.25f);
  painter_.tools().key(Key::left_bracket, 0);
  EXPECT_FLOAT_EQ(painter_.brushes().brush().shape.radius, r);
  paint::Brush bad = painter_.brushes().brush();
  bad.shape.radius = -1;
  EXPECT_FALSE(painter_.brushes().set_brush(bad));
  EXPECT_FLOAT_EQ(painter_.brushes().brush().shape.radius, r);
  ASSERT_NE(painter_.messages().last_error(), nullptr);
}

TEST_F(PainterTest, EyedropperTakesTheColourUnderTheCursor) {
  Mesh mesh = facing_grid();
  mesh.ensure_colors();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    if (mesh.positions[v].x() < 0) mesh.colors[v] = {10, 200, 30, 255};
  ASSERT_TRUE(painter_.document().set_mesh(mesh, dir_ / "two.ply"));
  painter_.view().camera.elevation_deg = 0;
  painter_.tools().mouse_button(MouseButton::left, true, 80, 150, modifier::kAlt);
  painter_.tools().mouse_button(MouseButton::left, false, 80, 150, modifier::kAlt);
  EXPECT_EQ(painter_.brushes().brush_color(), (Rgba8{10, 200, 30, 255}));
  painter_.tools().set_tool(Tool::eyedropper);
  painter_.tools().mouse_button(MouseButton::left, true, 220, 150, 0);
  EXPECT_EQ(painter_.brushes().brush_color(), kWhite);
  // Nothing was painted by either.
  EXPECT_FALSE(painter_.document().can_undo());
}

TEST_F(PainterTest, ViewKeysAndCameraDrags) {
  EXPECT_FALSE(painter_.frame_desc().wireframe);
  painter_.tools().key(Key::w, 0);
  painter_.draw_frame();
  EXPECT_TRUE(renderer_.frames().back().wireframe);
  const float az = painter_.view().camera.azimuth_deg;
  painter_.tools().mouse_button(MouseButton::right, true, 100, 100, 0);
  painter_.tools().mouse_move(120, 100);
  painter_.tools().mouse_button(MouseButton::right, false, 120, 100, 0);
  EXPECT_NE(painter_.view().camera.azimuth_deg, az);
  const Vec3f target = painter_.view().camera.target;
  painter_.tools().mouse_button(MouseButton::middle, true, 100, 100, 0);
  painter_.tools().mouse_move(130, 90);
  painter_.tools().mouse_button(MouseButton::middle, false, 130, 90, 0);
  EXPECT_GT((painter_.view().camera.target - target).norm(), 0.0f);
  const float distance = painter_.view().camera.distance;
  painter_.tools().scroll(2);
  EXPECT_LT(painter_.view().camera.distance, distance);
  painter_.tools().key(Key::f, 0);
  EXPECT_NEAR(painter_.view().camera.target.norm(), 0.0f, 1e-5f);
  // Right drags never paint.
  EXPECT_FALSE(painter_.document().can_undo());
}

TEST_F(PainterTest, BrushVolumeIsDrawnAtTheCursor) {
  painter_.tools().mouse_move(150, 150);
  painter_.draw_frame();
  const render::Overlay& overlay = renderer_.last_overlay();
  ASSERT_FALSE(overlay.lines.empty());
  const Vec3f tip = plane_hit(150, 150);
  for (const auto& v : overlay.lines) EXPECT_NEAR((v.position - tip).norm(), 0.1f, 1e-3f);
  painter_.view().show_brush = false;
  painter_.draw_frame();
  EXPECT_TRUE(renderer_.last_overlay().lines.empty());
}

TEST_F(PainterTest, DisplayScaleShrinksTrianglesOnScreen) {
  const float before = painter_.mean_edge_pixels();
  EXPECT_GT(before, 1.0f);
  painter_.view().camera.display_scale = 0.25f;
  EXPECT_NEAR(painter_.mean_edge_pixels(), before / 4, 1e-3f);
  painter_.draw_frame();
  EXPECT_FLOAT_EQ(renderer_.frames().back().model(0, 0), 0.25f);
}

tracking::PoseSample sample_at(const Vec3d& p, bool pressed,
                               const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  tracking::PoseSample s;
  s.position = p;
  s.orientation = q;
  s.pressed = pressed;
  return s;
}

// Registration step 4, hand refinement: dragging with the move-samples tool moves the alignment in the
// view plane by the drag over the pixels per mesh unit at the target (closed form from the camera).
TEST_F(PainterTest, DraggingTheSamplesMovesTheAlignmentInTheViewPlane) {
  RegistrationWizard& wizard = *painter_.document().wizard();
  wizard.set_mesh_from_tracker(Similarity{});
  painter_.tools().set_tool(Tool::move_samples);
  const double ppu = painter_.view().camera.pixels_per_unit_at_target(kSize);
  const Eigen::Matrix4f view = painter_.view().camera.view();
  const Vec3d right = view.block<1, 3>(0, 0).transpose().cast<double>();
  const Vec3d up = view.block<1, 3>(1, 0).transpose().cast<double>();
  painter_.tools().mouse_move(100, 100);
  painter_.tools().mouse_button(MouseButton::left, true, 100, 100, 0);
  painter_.tools().mouse_move(130, 90);  // 30 px right, 10 px up (screen y grows downwards)
  painter_.tools().mouse_button(MouseButton::left, false, 130, 90, 0);
  const Vec3d expected = (30.0 * right + 10.0 * up) / ppu;
  const Vec3d moved = wizard.mesh_from_tracker().apply(Vec3d::Zero());
  EXPECT_GT(expected.norm(), 0.0);
  EXPECT_NEAR((moved - expected).norm(), 0.0, 1e-5 * expected.norm());
  EXPECT_NEAR(wizard.mesh_from_tracker().scale, 1.0, 1e-12);
  EXPECT_NEAR(wizard.mesh_from_tracker().rotation.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
  // The drag painted nothing: the tool was not the brush.
  for (const Rgba8& c : painter_.document().mesh().colors) ASSERT_NE(c, kRed);
}

TEST_F(PainterTest, TrackerSamplesFeedTheWizardAndThenPaint) {
  RegistrationWizard& wizard = *painter_.document().wizard();
  // Step 1: only samples with the button held are collected.
  std::vector<tracking::PoseSample> samples = {sample_at({0, 0, 1}, false), sample_at({0.1, 0, 0}, true),
                                               sample_at({0.2, 0, 0}, true)};
  painter_.stylus().tracker_samples(samples);
  EXPECT_EQ(wizard.samples().size(), 2u);
  // Step 2: a press averages to one tracker point.
  wizard.go_to(WizardStep::pairs);
  samples = {sample_at({1, 1, 1}, true), sample_at({1.2, 1, 1}, true), sample_at({1.1, 1, 1}, false)};
  painter_.stylus().tracker_samples(samples);
  ASSERT_TRUE(wizard.pending_tracker_point());
  EXPECT_NEAR((*wizard.pending_tracker_point() - Vec3d(1.1, 1, 1)).norm(), 0, 1e-12);
  painter_.tools().set_tool(Tool::pick_pair);
  painter_.tools().mouse_button(MouseButton::left, true, 150, 150, 0);
  ASSERT_EQ(wizard.pairs().size(), 1u);
  EXPECT_NEAR((wizard.pairs()[0].mesh - plane_hit(150, 150).cast<double>()).norm(), 0, 1e-4);
  painter_.tools().set_tool(Tool::paint);

  // Registered (identity: tracker = mesh frame): a held button paints at the tip, pointing along +X turned
  // to -z (into the grid).
  wizard.set_mesh_from_tracker(Similarity{});
  wizard.go_to(WizardStep::done);
  const Eigen::Quaterniond down(Eigen::AngleAxisd(EIGEN_PI / 2, Vec3d::UnitY()));  // +X → -Z
  samples = {sample_at({0.5, 0.5, 0.02}, true, down), sample_at({0.6, 0.5, 0.02}, true, down),
             sample_at({0.6, 0.5, 0.5}, false, down)};
  painter_.stylus().tracker_samples(samples);
  const Mesh& mesh = painter_.document().mesh();
  std::size_t red = 0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const float d = distance_to_segment(mesh.positions[v], Vec3f(0.5f, 0.5f, 0), Vec3f(0.6f, 0.5f, 0));
    if (d < 0.05f) {
      EXPECT_EQ(mesh.colors[v], kRed);
    }
    if (d > 0.11f) {
      EXPECT_EQ(mesh.colors[v], kWhite);
    }
    red += mesh.colors[v] == kRed;
  }
  EXPECT_GT(red, 10u);
  ASSERT_TRUE(painter_.stylus().stylus_pose());
  EXPECT_NEAR((painter_.stylus().stylus_pose()->direction() - Vec3f(0, 0, -1)).norm(), 0, 1e-5f);
  painter_.draw_frame();
  EXPECT_FALSE(renderer_.last_overlay().lines.empty());
  EXPECT_TRUE(painter_.document().can_undo());
}

}  // namespace
}  // namespace scanpaint::app
