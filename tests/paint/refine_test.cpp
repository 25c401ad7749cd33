// Refinement under the brush: a checkerboard finer than the mesh is resolved where the brush paints it, the
// rest of the mesh is untouched, the split mesh stays conforming, and undo restores it bit for bit.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/topology.h"
#include "geometry_checks.h"
#include "paint/canvas.h"
#include "paint_fixtures.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

using test::kWhite;

constexpr Rgba8 kBlack{0, 0, 0, 255};

// A checkerboard in x and y with square cells of `cell`: the closed form the paint should show.
class Checker final : public ColorSource {
 public:
  explicit Checker(float cell) : cell_(cell) {}
  static bool black_at(float x, float y, float cell) {
    return (static_cast<long>(std::floor(x / cell)) + static_cast<long>(std::floor(y / cell))) % 2 == 0;
  }
  Rgba8 color_at(std::uint32_t, const Vec3f& p) const override {
    return black_at(p.x(), p.y(), cell_) ? kBlack : kWhite;
  }
  float detail_length() const override { return cell_; }

 private:
  float cell_;
};

// The mesh's colour (interpolated over the triangle holding (x, y) in the z = 0 plane) is dark.
std::optional<bool> dark_at(const Mesh& m, float x, float y) {
  for (const Triangle& t : m.triangles) {
    const Eigen::Vector2d a = m.positions[t[0]].head<2>().cast<double>(), b = m.positions[t[1]].head<2>().cast<double>(),
                          c = m.positions[t[2]].head<2>().cast<double>();
    const Eigen::Vector2d p(x, y);
    const auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& w) { return u.x() * w.y() - u.y() * w.x(); };
    const double area = cross(b - a, c - a);
    if (std::abs(area) < 1e-14) continue;
    const double l1 = cross(c - b, p - b) / area, l2 = cross(a - c, p - c) / area, l3 = cross(b - a, p - a) / area;
    if (l1 < -1e-9 || l2 < -1e-9 || l3 < -1e-9) continue;
    const double value = l1 * m.colors[t[0]].r + l2 * m.colors[t[1]].r + l3 * m.colors[t[2]].r;
    return value < 127.5;
  }
  return std::nullopt;
}

// The fraction of points on a row of lines through the brush where the mesh shows the checkerboard's colour.
double agreement(const Mesh& m, float cell, float centre, float half_width) {
  int good = 0, total = 0;
  for (int line = 0; line < 5; ++line) {
    const float y = centre - 0.5f * half_width + 0.25f * half_width * static_cast<float>(line) + 0.0037f;
    for (int i = 0; i <= 200; ++i) {
      const float x = centre - half_width + 2.0f * half_width * static_cast<float>(i) / 200.0f + 0.0011f;
      const std::optional<bool> dark = dark_at(m, x, y);
      if (!dark) continue;
      ++total;
      if (*dark == Checker::black_at(x, y, cell)) ++good;
    }
  }
  return total > 0 ? static_cast<double>(good) / total : 0.0;
}

Brush checker_brush(float radius, float cell, bool refine) {
  Brush b;
  b.shape.radius = radius;
  b.source = std::make_shared<Checker>(cell);
  b.refine = refine;
  return b;
}

TEST(Refine, ResolvesACheckerboardTheMeshCannotShow) {
  const float cell = 0.1f, radius = 0.6f;
  const Vec3f tip(1.0f, 1.0f, 0.0f);
  Mesh coarse = scanpaint::test::grid_plane(8, 8, 0.25f);  // edges 0.25 and 0.35: two and a half cells
  Mesh refined = coarse;
  {
    Canvas canvas(coarse, checker_brush(radius, cell, false));
    canvas.paint(BrushPose::pointing(tip, Vec3f(0, 0, -1)));
    canvas.end_stroke();
  }
  Canvas canvas(refined, checker_brush(radius, cell, true));
  const Mesh before = refined;
  const ChangeSet& changes = canvas.paint(BrushPose::pointing(tip, Vec3f(0, 0, -1)));
  EXPECT_TRUE(changes.topology);
  canvas.end_stroke();
  const double unrefined_score = agreement(coarse, cell, 1.0f, 0.4f);
  const double refined_score = agreement(refined, cell, 1.0f, 0.4f);
  RecordProperty("agreement_unrefined", std::to_string(unrefined_score));
  RecordProperty("agreement_refined", std::to_string(refined_score));
  // Vertices two to a cell (edges at most half a cell) show the pattern up to the blur of interpolation
  // across each cell border; edges of two and a half cells alias it into noise.
  EXPECT_LT(unrefined_score, 0.62) << "refined " << refined_score;
  EXPECT_GT(refined_score, 0.7) << "unrefined " << unrefined_score;
  EXPECT_GT(refined_score - unrefined_score, 0.15);

  // Every edge touching the brush is at most half a cell.
  for (const Triangle& t : refined.triangles)
    for (int k = 0; k < 3; ++k) {
      const Vec3f a = refined.positions[t[k]], b = refined.positions[t[(k + 1) % 3]];
      if ((a - tip).norm() < radius - 0.05f && (b - tip).norm() < radius - 0.05f) {
        EXPECT_LE((a - b).norm(), 0.5f * cell * (1 + 1e-5f));
      }
    }
  // Conforming: the plane's rim is all the boundary there is (a T-junction would add boundary edges).
  const TopologyReport report = analyze_topology(refined, build_topology(refined));
  EXPECT_EQ(report.boundary_edges, 32u);
  EXPECT_EQ(report.nonmanifold_edges, 0u);
  EXPECT_EQ(report.degenerate_faces, 0u);
  EXPECT_GT(test::min_angle_deg(refined), 20.0);

  // Away from the stroke nothing changed: original vertices keep index, position and colour; triangles far
  // from the brush are the same triangles.
  const float far = radius + 0.36f;  // one coarse diagonal beyond the brush
  for (std::size_t v = 0; v < before.vertex_count(); ++v) {
    EXPECT_EQ(refined.positions[v], before.positions[v]);
    if ((before.positions[v] - tip).norm() > far) {
      EXPECT_EQ(refined.colors[v], before.colors[v]) << v;
    }
  }
  std::size_t far_faces = 0;
  for (std::size_t f = 0; f < before.face_count(); ++f) {
    const Triangle& t = before.triangles[f];
    bool is_far = true;
    for (const std::uint32_t v : t) is_far = is_far && (before.positions[v] - tip).norm() > far;
    if (!is_far) continue;
    ++far_faces;
    EXPECT_EQ(refined.triangles[f], t) << f;
  }
  EXPECT_GT(far_faces, 10u);

  test::expect_index_matches_rebuilt(canvas, 11, false);
  canvas.undo();
  test::expect_bitwise_equal(refined, before);
  test::expect_index_matches_rebuilt(canvas, 12, false);
}

// The UV of a point of the plane in chart 0 (x <= 1) or chart 1 (x >= 1): two affine maps that differ on
// the seam x = 1, so a vertex there has one texture coordinate per chart.
Vec2f chart_uv(int chart, const Vec3f& p) {
  return chart == 0 ? Vec2f(0.2f * p.x(), 0.4f * p.y()) : Vec2f(0.55f + 0.2f * (p.x() - 1.0f), 0.1f + 0.4f * p.y());
}
int chart_of(const Mesh& m, std::size_t f) {
  const Triangle& t = m.triangles[f];
  return (m.positions[t[0]].x() + m.positions[t[1]].x() + m.positions[t[2]].x()) / 3.0f < 1.0f ? 0 : 1;
}
int texture_of(const Mesh& m, std::size_t f) {
  const Triangle& t = m.triangles[f];
  return (m.positions[t[0]].y() + m.positions[t[1]].y() + m.positions[t[2]].y()) / 3.0f < 1.0f ? 0 : 1;
}

// Refinement of a textured plane across a UV seam: every corner of every face, old or new, has its chart's
// affine map of its position (the mean of its edge's ends' UVs is exactly that map's value, up to rounding),
// each face keeps its region's texture, the seam stays two-sided along its new vertices, and undo and redo
// restore texture coordinates and texture indices bit for bit.
TEST(Refine, TexturedPlaneKeepsEachChartsMapAcrossTheSeamThroughSplitsAndUndo) {
  Mesh mesh = scanpaint::test::grid_plane(8, 8, 0.25f);  // [0, 2]², the seam at x = 1
  const auto n = static_cast<std::uint32_t>(mesh.vertex_count());
  for (int chart = 0; chart < 2; ++chart)
    for (std::uint32_t v = 0; v < n; ++v) mesh.uvs.push_back(chart_uv(chart, mesh.positions[v]));
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const std::uint32_t offset = chart_of(mesh, f) == 0 ? 0 : n;
    const Triangle& t = mesh.triangles[f];
    mesh.uv_triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    mesh.face_textures.push_back(static_cast<std::uint16_t>(texture_of(mesh, f)));
  }
  mesh.textures.push_back(Texture{"a.png", 2, 2, std::vector<Rgba8>(4, Rgba8{1, 2, 3, 255})});
  mesh.textures.push_back(Texture{"b.png", 1, 1, std::vector<Rgba8>(1, Rgba8{4, 5, 6, 255})});
  mesh.validate();
  Canvas canvas(mesh, checker_brush(0.6f, 0.1f, true));
  const Mesh before = mesh;
  canvas.paint(BrushPose::pointing(Vec3f(1.0f, 1.0f, 0.0f), Vec3f(0, 0, -1)));
  canvas.end_stroke();
  ASSERT_GT(mesh.face_count(), before.face_count() + 50);
  ASSERT_NO_THROW(mesh.validate());
  ASSERT_EQ(mesh.uv_triangles.size(), mesh.face_count());
  ASSERT_EQ(mesh.face_textures.size(), mesh.face_count());
  std::vector<std::vector<std::uint32_t>> uvs_of(mesh.vertex_count());
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const int chart = chart_of(mesh, f);
    EXPECT_EQ(mesh.face_textures[f], texture_of(mesh, f)) << f;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[f][k], u = mesh.uv_triangles[f][k];
      EXPECT_LT((mesh.uvs[u] - chart_uv(chart, mesh.positions[v])).norm(), 1e-6f) << "face " << f << " corner " << k;
      if (std::find(uvs_of[v].begin(), uvs_of[v].end(), u) == uvs_of[v].end()) uvs_of[v].push_back(u);
    }
  }
  // The seam: every vertex on x = 1 between two faces of each chart has two texture coordinates, the rest one.
  std::size_t seam_vertices = 0, new_seam_vertices = 0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (uvs_of[v].empty()) continue;
    const bool on_seam = mesh.positions[v].x() == 1.0f;
    EXPECT_EQ(uvs_of[v].size(), on_seam ? 2u : 1u) << v;
    if (on_seam) {
      ++seam_vertices;
      if (v >= before.vertex_count()) ++new_seam_vertices;
    }
  }
  EXPECT_GT(new_seam_vertices, 4u) << seam_vertices;
  const Mesh after = mesh;
  canvas.undo();
  test::expect_bitwise_equal(mesh, before);
  EXPECT_TRUE(test::same_bytes(mesh.uvs, before.uvs));
  EXPECT_EQ(mesh.uv_triangles, before.uv_triangles);
  EXPECT_EQ(mesh.face_textures, before.face_textures);
  canvas.redo();
  test::expect_bitwise_equal(mesh, after);
  EXPECT_TRUE(test::same_bytes(mesh.uvs, after.uvs));
  EXPECT_EQ(mesh.uv_triangles, after.uv_triangles);
  EXPECT_EQ(mesh.face_textures, after.face_textures);
  test::expect_index_matches_rebuilt(canvas, 13, false);
}

TEST(Refine, SourcesWithoutDetailAndBrushesWithoutRefineLeaveTopologyAlone) {
  Mesh mesh = scanpaint::test::grid_plane(8, 8, 0.25f);
  Brush brush = checker_brush(0.6f, 0.1f, true);
  brush.source = std::make_shared<SolidColor>(kBlack);  // detail_length() == 0
  Canvas canvas(mesh, brush);
  const ChangeSet& changes = canvas.paint(BrushPose::pointing(Vec3f(1, 1, 0), Vec3f(0, 0, -1)));
  EXPECT_FALSE(changes.topology);
  EXPECT_EQ(mesh.vertex_count(), 81u);
  canvas.set_brush(checker_brush(0.6f, 0.1f, false));
  canvas.paint(BrushPose::pointing(Vec3f(1, 1, 0), Vec3f(0, 0, -1)));
  EXPECT_EQ(mesh.vertex_count(), 81u);
}

TEST(Refine, FloorAndCapBoundTheSplitting) {
  Mesh mesh = scanpaint::test::grid_plane(8, 8, 0.25f);
  const float mean_edge_floor = 0.25f / 64.0f;  // below any floor the canvas may use (1/32 mean edge)
  Canvas canvas(mesh, checker_brush(0.1f, 1e-6f, true));
  canvas.paint(BrushPose::pointing(Vec3f(1.02f, 0.97f, 0.0f), Vec3f(0, 0, -1)));
  canvas.end_stroke();
  EXPECT_GT(mesh.vertex_count(), 81u);
  EXPECT_LE(mesh.vertex_count() - 81u, std::size_t{1} << 15);
  for (const Triangle& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      EXPECT_GE((mesh.positions[t[k]] - mesh.positions[t[(k + 1) % 3]]).norm(), mean_edge_floor);
  const TopologyReport report = analyze_topology(mesh, build_topology(mesh));
  EXPECT_EQ(report.boundary_edges, 32u);
  EXPECT_EQ(report.nonmanifold_edges, 0u);
}

}  // namespace
}  // namespace scanpaint::paint
