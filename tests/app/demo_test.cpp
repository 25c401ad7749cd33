// The demo's headless session: the virtual Fastrak scans the bunny, the registration is automatic, each
// brush paints a stroke (the object turned and shifted half way, its sensor on station 2), and the outputs
// appear.
#include "app/demo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "render/image.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

// The distance from p to the nearest of `points` (a stroke's few hundred true tip positions).
double distance_to_nearest(const Vec3d& p, const std::vector<Eigen::Vector3d>& points) {
  double best = INFINITY;
  for (const Eigen::Vector3d& q : points) best = std::min(best, (p - q).squaredNorm());
  return std::sqrt(best);
}

// A sphere stroke painted where the stylus truly touched: every vertex in its exact colours lies within
// the brush (plus `tolerance`) of the virtual stylus's true tips, mapped into mesh coordinates through the
// object's placement at each moment; and nearly every tip has such a vertex within the brush.
void expect_paint_follows_the_true_tips(const DemoStrokeTruth& truth, const Mesh& painted, double tolerance) {
  SCOPED_TRACE(truth.name);
  ASSERT_GT(truth.tips.size(), 20u);
  std::vector<Vec3d> stroke_vertices;
  for (std::size_t v = 0; v < painted.vertex_count(); ++v)
    if (std::find(truth.colors.begin(), truth.colors.end(), painted.colors[v]) != truth.colors.end())
      stroke_vertices.push_back(painted.positions[v].cast<double>());
  ASSERT_GT(stroke_vertices.size(), 50u);
  std::size_t outside = 0;
  double farthest = 0;
  for (const Vec3d& p : stroke_vertices) {
    const double d = distance_to_nearest(p, truth.tips);
    farthest = std::max(farthest, d);
    outside += d > truth.radius + tolerance;
  }
  EXPECT_EQ(outside, 0u) << "of " << stroke_vertices.size() << " vertices; the farthest is " << farthest
                         << " from the true tips, the brush radius " << truth.radius;
  std::size_t covered = 0;
  for (const Eigen::Vector3d& tip : truth.tips) covered += distance_to_nearest(tip, stroke_vertices) <= truth.radius;
  EXPECT_GT(covered, truth.tips.size() * 9 / 10) << covered << " of " << truth.tips.size() << " tips";
}

// Area-weighted vertex normals of the unpainted mesh, computed here from its triangles.
std::vector<Vec3f> vertex_normals(const Mesh& mesh) {
  std::vector<Vec3f> n(mesh.vertex_count(), Vec3f::Zero());
  for (const Triangle& t : mesh.triangles) {
    const Vec3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
    const Vec3f face = (b - a).cross(c - a);
    for (int i = 0; i < 3; ++i) n[t[i]] += face;
  }
  for (Vec3f& v : n) v.normalize();
  return n;
}

TEST(Demo, HeadlessSessionRegistersPaintsAndWrites) {
  test::TempDir dir;
  // The same capability check the demo makes: when it finds headless GL, the renders must be there.
  const bool headless_gl = make_headless_renderer().context != nullptr;
  DemoOptions options;
  options.mesh = test::glmark2_bunny_path();
  options.output_dir = dir / "out";
  options.quick = true;
  options.width = 320;
  options.height = 240;
  std::ostringstream log;
  const DemoReport report = run_headless_demo(options, log);
  SCOPED_TRACE(log.str());

  ASSERT_TRUE(report.registration);
  EXPECT_GT(report.registration_samples, 200u);
  EXPECT_LT(report.registration_error_relative, 0.02) << "against the virtual Fastrak's hidden placement";
  // One stroke per planned brush and one with the mouse.
  EXPECT_GE(report.strokes.size(), 5u);
  EXPECT_EQ(report.strokes.back(), "mouse sphere");
  for (const char* name : {"checkerboard texture", "displacement (pull)"})
    EXPECT_NE(std::find(report.strokes.begin(), report.strokes.end(), name), report.strokes.end()) << name;
  EXPECT_GT(report.vertices_painted, 500u);
  EXPECT_GT(report.samples_painted, 50u);
  // The lazy redraw sent a small share of the mesh per sample.
  const Mesh painted = io::read_mesh(dir / "out" / "bunny-painted.ply");
  const std::uint64_t full = painted.vertex_count() * 30 + painted.face_count() * 12;
  EXPECT_LT(report.partial_upload_bytes / std::max<std::size_t>(report.samples_painted, 1), full / 50);

  // The files it lists exist; the PLY and GLB hold the same paint. The displacement's splits appended
  // vertices after the original ones.
  const Mesh original = io::read_mesh(test::glmark2_bunny_path());
  ASSERT_GT(painted.vertex_count(), original.vertex_count());
  EXPECT_EQ(painted.vertex_count() - original.vertex_count(), report.vertices_added);
  EXPECT_GT(painted.face_count(), original.face_count());
  const Mesh glb = io::read_mesh(dir / "out" / "bunny-painted.glb");
  EXPECT_EQ(glb.colors, painted.colors);
  EXPECT_EQ(glb.vertex_count(), painted.vertex_count());

  // The textured stroke left both checkerboard colours (no other brush paints them).
  std::size_t texture_counts[2] = {0, 0};
  for (const Rgba8& c : painted.colors)
    for (int i = 0; i < 2; ++i) texture_counts[i] += c == report.texture_colors[i];
  EXPECT_GT(texture_counts[0], 20u);
  EXPECT_GT(texture_counts[1], 20u);

  // The pull moved original vertices outward, along their normals (the stylus is outside the surface).
  const std::vector<Vec3f> normals = vertex_normals(original);
  const float original_diagonal = bounds(original).diagonal();
  std::size_t moved = 0, outward = 0;
  double highest = 0;
  for (std::size_t v = 0; v < original.vertex_count(); ++v) {
    const Vec3f d = painted.positions[v] - original.positions[v];
    if (d.norm() < 1e-6f * original_diagonal) continue;
    ++moved;
    const float along = d.dot(normals[v]);
    outward += along > 0;
    highest = std::max<double>(highest, along);
  }
  EXPECT_GT(moved, 20u);
  EXPECT_GT(outward, moved * 9 / 10) << outward << " of " << moved << " moved outward";
  EXPECT_GT(highest, 1e-3 * original_diagonal);
  // Half way the object turned and shifted, with one registration: the strokes before and after the move
  // land where the stylus truly touched the object. Without its sensor they would land far off.
  EXPECT_GT(report.object_turn_deg, 20);
  EXPECT_GT(report.object_shift_in, 1);
  ASSERT_FALSE(report.first_stroke_after_move.empty());
  EXPECT_NE(std::find(report.strokes.begin(), report.strokes.end(), report.first_stroke_after_move),
            report.strokes.end());
  ASSERT_EQ(report.stroke_truth.size() + 1, report.strokes.size()) << "one truth per tracker stroke";
  const double tolerance = report.registration_error + 0.01 * original_diagonal;
  std::size_t checked_before = 0, checked_after = 0;
  for (const DemoStrokeTruth& truth : report.stroke_truth) {
    if (truth.after_move) {
      EXPECT_GT(truth.unreferenced_offset, 4 * (truth.radius + tolerance)) << truth.name;
    }
    if (truth.colors.empty()) continue;
    expect_paint_follows_the_true_tips(truth, painted, tolerance);
    ++(truth.after_move ? checked_after : checked_before);
  }
  EXPECT_GE(checked_before, 1u);
  EXPECT_GE(checked_after, 1u);

  std::size_t coloured = 0;
  for (const Rgba8& c : painted.colors) coloured += !(c == Rgba8{255, 255, 255, 255});
  EXPECT_GT(coloured, 500u);
  for (const auto& f : report.files) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  const auto front = dir / "out" / "bunny-painted-az000.png";
  if (!headless_gl) {
    EXPECT_NE(log.str().find("no headless OpenGL"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(front));
  } else {
    for (const char* side : {"000", "090", "180", "270"})
      EXPECT_TRUE(std::filesystem::exists(dir / "out" / ("bunny-painted-az" + std::string(side) + ".png"))) << side;
    ASSERT_TRUE(std::filesystem::exists(front));
    const render::RgbaImage image = render::read_image(front);
    EXPECT_EQ(image.width, 320);
    // Paint shows in the render: some strongly coloured pixels.
    int saturated = 0;
    for (const Rgba8& p : image.pixels) saturated += std::max({p.r, p.g, p.b}) - std::min({p.r, p.g, p.b}) > 80;
    EXPECT_GT(saturated, 100);
    // The projector's image (a virtual projector calibrated from virtual touches): the paint on black.
    const render::RgbaImage projected = render::read_image(dir / "out" / "bunny-projector.png");
    EXPECT_EQ(projected.width, 1280);
    EXPECT_EQ(projected.height, 720);
    std::size_t black = 0, paint = 0;
    for (const Rgba8& p : projected.pixels) {
      black += p.r + p.g + p.b == 0;
      paint += std::max({p.r, p.g, p.b}) - std::min({p.r, p.g, p.b}) > 80;
    }
    EXPECT_GT(black, projected.pixels.size() / 2);
    EXPECT_GT(paint, 200u);
    EXPECT_NE(log.str().find("virtual touches"), std::string::npos);
  }
  EXPECT_NE(log.str().find("wrote"), std::string::npos);
}

TEST(Demo, MissingMeshIsAnError) {
  test::TempDir dir;
  DemoOptions options;
  options.mesh = dir / "missing.obj";
  options.output_dir = dir / "out";
  std::ostringstream log;
  EXPECT_THROW(run_headless_demo(options, log), IoError);
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
}  // namespace scanpaint::app
