// The displacement brush: closed-form motion on a plane, splitting after strong pulls (edge bound, no
// slivers, closed manifold stays so), original indices kept, undo and redo bit for bit, and the incremental
// index against one rebuilt from scratch.

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>

#include "core/errors.h"
#include "core/topology.h"
#include "geometry_checks.h"
#include "io/mesh_io.h"
#include "paint_fixtures.h"
#include "paint/canvas.h"
#include "spatial/triangle_distance.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

using test::expect_bitwise_equal;

Brush displace_brush(float radius, float amount, int sign, float max_edge, FilterKind kind = FilterKind::distance) {
  Brush b;
  b.shape.radius = radius;
  b.filter.kind = kind;
  b.filter.alpha = 1.0f;
  b.filter.falloff = Falloff::linear;
  b.displace = Displacement{amount, sign, max_edge};
  return b;
}

bool same(const Vec3f& a, const Vec3f& b) { return std::memcmp(a.data(), b.data(), sizeof(Vec3f)) == 0; }

TEST(Displace, PlaneMovesByFalloffScaledAmountClosedForm) {
  for (const int sign : {1, -1}) {
    Mesh mesh = scanpaint::test::grid_plane(40, 40, 0.05f);  // 2 x 2, facing +z
    const float radius = 0.4f, amount = 0.1f;
    Canvas canvas(mesh, displace_brush(radius, amount, sign, 10.0f));
    const Mesh before = mesh;
    const Vec3f tip(1.01f, 0.97f, 0.0f);
    const ChangeSet& changes = canvas.paint(BrushPose::pointing(tip, Vec3f(0, 0, -1)));
    EXPECT_TRUE(changes.geometry);
    EXPECT_FALSE(changes.topology);
    ASSERT_EQ(mesh.vertex_count(), before.vertex_count());
    std::size_t inside = 0;
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      const Vec3f& p0 = before.positions[v];
      const double d = (p0 - tip).cast<double>().norm();
      if (d <= radius) {
        ++inside;
        // Pull (+1) moves against the brush direction -z, i.e. up.
        const double expected = sign * amount * (1.0 - d / radius);
        EXPECT_NEAR(mesh.positions[v].z(), expected, 1e-6) << v;
        EXPECT_EQ(mesh.positions[v].x(), p0.x());
        EXPECT_EQ(mesh.positions[v].y(), p0.y());
      } else {
        EXPECT_TRUE(same(mesh.positions[v], p0)) << "vertex " << v << " outside the brush moved";
      }
    }
    EXPECT_GT(inside, 150u);
    // Normals: those of the displaced region and its ring equal a from-scratch computation; the rest are
    // the plane's.
    Mesh reference = mesh;
    compute_vertex_normals(reference);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      EXPECT_NEAR((mesh.normals[v] - reference.normals[v]).norm(), 0.0f, 1e-5f) << v;
      if ((before.positions[v] - tip).norm() > radius + 0.2f) {
        EXPECT_TRUE(same(mesh.normals[v], before.normals[v]));
      }
    }
  }
}

TEST(Displace, OverFilterMovesEveryReachedVertexByAmount) {
  Mesh mesh = scanpaint::test::grid_plane(20, 20, 0.1f);
  Canvas canvas(mesh, displace_brush(0.35f, 0.05f, -1, 10.0f, FilterKind::over));
  const Mesh before = mesh;
  const Vec3f tip(1.0f, 1.0f, 0.0f);
  canvas.paint(BrushPose::pointing(tip, Vec3f(0, 0, -1)));
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const bool in = (before.positions[v] - tip).norm() <= 0.35f;
    EXPECT_NEAR(mesh.positions[v].z(), in ? -0.05f : 0.0f, 1e-7f) << v;
  }
}

struct PullResult {
  Mesh before, after;
};

// Pulls the north cap of an icosphere far out, 40 samples at a drifting pose.
void pull_cap(Canvas& canvas, int samples) {
  canvas.begin_stroke();
  for (int i = 0; i < samples; ++i) {
    const float x = 0.01f * static_cast<float>(i % 7);
    canvas.paint(BrushPose::pointing(Vec3f(x, 0.0f, 1.05f), Vec3f(0, 0, -1)));
  }
  canvas.end_stroke();
}

TEST(Displace, StrongPullsSplitEdgesKeepManifoldAndNoSlivers) {
  Mesh mesh = scanpaint::test::icosphere(3);
  const std::size_t original_vertices = mesh.vertex_count(), original_faces = mesh.face_count();
  const float max_edge = 0.2f;
  ASSERT_LT(test::longest_edge(mesh), max_edge);
  const double original_min_angle = test::min_angle_deg(mesh);
  Brush brush = displace_brush(0.5f, 0.04f, 1, max_edge);
  brush.filter.falloff = Falloff::smooth;
  brush.occlusion = Occlusion::none;
  Canvas canvas(mesh, brush);
  const Mesh before = mesh;
  pull_cap(canvas, 40);
  // The cap rose towards the tip and past it, until it left the brush: far past the edge bound.
  float top = 0;
  for (const Vec3f& p : mesh.positions) top = std::max(top, p.z());
  EXPECT_GT(top, 1.4f);
  EXPECT_GT(mesh.vertex_count(), original_vertices + 100);
  EXPECT_EQ(mesh.face_count() - original_faces, 2 * (mesh.vertex_count() - original_vertices));
  EXPECT_LE(test::longest_edge(mesh), max_edge * (1 + 1e-5));
  const double min_angle = test::min_angle_deg(mesh);
  RecordProperty("min_angle_deg", std::to_string(min_angle));
  EXPECT_GT(original_min_angle, 50.0);
  EXPECT_GT(min_angle, 10.0) << "a sliver: " << min_angle << " degrees";
  const TopologyReport report = analyze_topology(mesh, build_topology(mesh));
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_EQ(report.nonmanifold_edges, 0u);
  EXPECT_EQ(report.degenerate_faces, 0u);
  EXPECT_EQ(report.duplicate_faces, 0u);
  EXPECT_EQ(report.components_with_faces, 1u);
  // Original vertices keep their indices; those the brush never reached keep their positions.
  for (std::size_t v = 0; v < original_vertices; ++v) {
    if (before.positions[v].z() < 1.05f - 0.5f - 0.07f) {
      EXPECT_TRUE(same(mesh.positions[v], before.positions[v])) << v;
    }
  }
}

TEST(Displace, UndoRestoresBitForBitAndRedoReapplies) {
  Mesh mesh = scanpaint::test::icosphere(3);
  Brush brush = displace_brush(0.5f, 0.04f, 1, 0.2f);
  brush.occlusion = Occlusion::none;
  brush.glue = true;  // the ray index exists from the start and follows every edit
  Canvas canvas(mesh, brush);
  scanpaint::test::randomize_colors(mesh, 7);
  const Mesh before = mesh;
  pull_cap(canvas, 25);
  const Mesh after = mesh;
  ASSERT_GT(after.vertex_count(), before.vertex_count());
  test::expect_index_matches_rebuilt(canvas, 1, /*check_rays=*/true);

  const ChangeSet& undone = canvas.undo();
  EXPECT_TRUE(undone.topology);
  EXPECT_TRUE(undone.geometry);
  expect_bitwise_equal(mesh, before);
  test::expect_index_matches_rebuilt(canvas, 2, true);

  const ChangeSet& redone = canvas.redo();
  EXPECT_TRUE(redone.topology);
  expect_bitwise_equal(mesh, after);
  test::expect_index_matches_rebuilt(canvas, 3, true);

  // A second stroke on top, then both undone.
  pull_cap(canvas, 10);
  canvas.undo();
  expect_bitwise_equal(mesh, after);
  canvas.undo();
  expect_bitwise_equal(mesh, before);
  test::expect_index_matches_rebuilt(canvas, 4, true);
  EXPECT_FALSE(canvas.can_undo());
}

// Undo cannot yet restore the texture coordinates of split faces, so on a textured mesh the displacement
// moves vertices and splits nothing: counts and UVs stay, and undo gives the textured mesh back exactly.
// A textured mesh splits like any other: each split corner gets the mean of its face's UVs at the edge's ends
// (core/remesh), a seamless map stays seamless, and undo and redo restore the texture coordinates bit for bit.
TEST(Displace, TexturedMeshSplitsWithItsTextureCoordinatesAndUndoesExactly) {
  Mesh mesh = scanpaint::test::icosphere(3);
  mesh.uvs.resize(mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Vec3f& p = mesh.positions[v];
    mesh.uvs[v] = Vec2f(0.5f + 0.5f * p.x(), 0.5f + 0.5f * p.y());
  }
  mesh.uv_triangles = mesh.triangles;
  mesh.textures.push_back(Texture{"t.png", 2, 2, std::vector<Rgba8>(4, Rgba8{10, 20, 30, 255})});
  mesh.validate();
  Brush brush = displace_brush(0.5f, 0.04f, 1, 0.2f);
  brush.occlusion = Occlusion::none;
  Canvas canvas(mesh, brush);
  const Mesh before = mesh;
  pull_cap(canvas, 25);
  EXPECT_GT(mesh.vertex_count(), before.vertex_count() + 20);  // the strong pull split edges
  EXPECT_GT(mesh.uvs.size(), before.uvs.size());
  ASSERT_EQ(mesh.uv_triangles.size(), mesh.face_count());
  EXPECT_NO_THROW(mesh.validate());
  EXPECT_LE(test::longest_edge(mesh), 0.2 * (1 + 1e-5));
  // One UV per vertex before (no seam): every split edge has one UV pair, so every vertex still has one UV
  // (a new one of its own), and the originals keep theirs.
  std::vector<std::int64_t> uv_of(mesh.vertex_count(), -1);
  for (std::size_t f = 0; f < mesh.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      std::int64_t& u = uv_of[mesh.triangles[f][k]];
      if (u < 0) u = mesh.uv_triangles[f][k];
      EXPECT_EQ(u, static_cast<std::int64_t>(mesh.uv_triangles[f][k])) << "a seam appeared at face " << f;
    }
  for (std::size_t v = 0; v < before.vertex_count(); ++v)
    if (uv_of[v] >= 0) EXPECT_EQ(uv_of[v], static_cast<std::int64_t>(v));
  const Mesh after = mesh;
  canvas.undo();
  expect_bitwise_equal(mesh, before);
  EXPECT_TRUE(test::same_bytes(mesh.uvs, before.uvs));
  EXPECT_EQ(mesh.uv_triangles, before.uv_triangles);
  EXPECT_EQ(mesh.textures, before.textures);
  EXPECT_NO_THROW(mesh.validate());
  canvas.redo();
  expect_bitwise_equal(mesh, after);
  EXPECT_TRUE(test::same_bytes(mesh.uvs, after.uvs));
  EXPECT_EQ(mesh.uv_triangles, after.uv_triangles);
  canvas.undo();
  EXPECT_TRUE(test::same_bytes(mesh.uvs, before.uvs));
  EXPECT_EQ(mesh.uv_triangles, before.uv_triangles);
  test::expect_index_matches_rebuilt(canvas, 7, false);
}

TEST(Displace, PlaneStrokeIndexMatchesRebuilt) {
  Mesh mesh = scanpaint::test::grid_plane(30, 30, 0.05f);
  Brush brush = displace_brush(0.3f, 0.03f, 1, 0.08f);
  brush.occlusion = Occlusion::visible;
  Canvas canvas(mesh, brush);
  canvas.begin_stroke();
  for (int i = 0; i < 30; ++i)
    canvas.paint(BrushPose::pointing(Vec3f(0.4f + 0.03f * static_cast<float>(i), 0.7f, 0.0f), Vec3f(0, 0, -1)));
  canvas.end_stroke();
  EXPECT_GT(canvas.last_stats().splits + mesh.vertex_count(), 961u);
  EXPECT_GT(mesh.vertex_count(), 961u);
  EXPECT_LE(test::longest_edge(mesh), 0.08 * (1 + 1e-5));
  const TopologyReport report = analyze_topology(mesh, build_topology(mesh));
  EXPECT_EQ(report.boundary_edges, 4u * 30u);  // the rim is never reached: no T-junction, no hole
  EXPECT_EQ(report.nonmanifold_edges, 0u);
  test::expect_index_matches_rebuilt(canvas, 5, true);
}

TEST(Displace, FlatFillFollowsSplitTopology) {
  Mesh mesh = scanpaint::test::grid_plane(20, 20, 0.1f);
  Brush brush = displace_brush(0.4f, 0.08f, 1, 0.12f);
  brush.fill = Fill::flood;
  Canvas canvas(mesh, brush);
  for (int i = 0; i < 6; ++i) canvas.paint(BrushPose::pointing(Vec3f(1.0f, 1.0f, 0.0f), Vec3f(0, 0, -1)));
  canvas.end_stroke();
  // The flood reached the new vertices: the bump's apex rose 6 samples' worth.
  float top = 0;
  for (const Vec3f& p : mesh.positions) top = std::max(top, p.z());
  EXPECT_GT(top, 0.25f);
  test::expect_index_matches_rebuilt(canvas, 6, false);
}

TEST(Displace, ValidationNamesTheValue) {
  Brush brush;
  brush.displace = Displacement{0.0f, 1, 0.1f};
  EXPECT_THROW(validate_brush(brush), InvalidInput);
  brush.displace = Displacement{0.1f, 0, 0.1f};
  EXPECT_THROW(validate_brush(brush), InvalidInput);
  brush.displace = Displacement{0.1f, 1, -1.0f};
  EXPECT_THROW(validate_brush(brush), InvalidInput);
  brush.displace = Displacement{0.1f, 1, std::nanf("")};
  try {
    validate_brush(brush);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("max_edge_length"), std::string::npos);
  }
  brush.displace = Displacement{0.1f, -1, 0.1f};
  EXPECT_NO_THROW(validate_brush(brush));
}

// Glue during a displacement stroke finds the closest point without committing the ray index each sample;
// it must still be the true closest point of the displaced, split mesh (brute force over every face).
TEST(Displace, GlueFindsTheTrueClosestPointOfTheDisplacedMesh) {
  Mesh mesh = scanpaint::test::icosphere(3);
  Brush brush = displace_brush(0.5f, 0.04f, 1, 0.2f);
  brush.glue = true;
  brush.occlusion = Occlusion::none;
  Canvas canvas(mesh, brush);
  for (int i = 0; i < 12; ++i) canvas.paint(BrushPose::pointing(Vec3f(0.02f * i, 0.0f, 1.2f), Vec3f(0, 0, -1)));
  ASSERT_GT(mesh.vertex_count(), scanpaint::test::icosphere(3).vertex_count()) << "the pulls must split edges";
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  int checked = 0;
  for (int k = 0; k < 300; ++k) {
    const Vec3f p = Vec3f(unit(rng), unit(rng), unit(rng)).normalized() * (1.0f + 0.3f * unit(rng)) +
                    Vec3f(0, 0, k % 3 == 0 ? 0.4f : 0.0f);
    double best = std::numeric_limits<double>::infinity();
    for (const Triangle& t : mesh.triangles)
      best =
          std::min(best, spatial::closest_point_on_triangle(p, mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]])
                             .distance_squared);
    const Vec3f q = canvas.glue_point(p);
    EXPECT_NEAR((q - p).norm(), std::sqrt(best), 1e-5) << "point " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

// Ten one-sample pull strokes at the same point of the glmark2 bunny, with the edge bound at 1.5 mean edges so
// that every stroke splits: the case that corrupted the heap in `scanpaint replay` (its per-vertex flags, not
// the canvas; see ReplayCli.RepeatedDisplacementWithSplittingKeepsTheHeap). The canvas's index must match a
// rebuilt one, the topology keep its shape, and undo restore the input bit for bit.
TEST(Displace, RepeatedPullsAtOnePointOfTheBunnyKeepTheHeapAndIndexSound) {
  Mesh mesh = io::read_mesh(scanpaint::test::glmark2_bunny_path());
  if (!mesh.has_normals()) compute_vertex_normals(mesh);
  const auto mean_edge = static_cast<float>(test::mean_edge_length(mesh));
  const float radius = 0.03f * bounds(mesh).diagonal();
  Brush brush = displace_brush(radius, radius / 8.0f, 1, 1.5f * mean_edge);
  brush.filter.falloff = Falloff::smooth;
  Canvas canvas(mesh, brush);
  const Mesh before = mesh;
  const std::size_t original = mesh.vertex_count();
  for (const std::uint32_t seed_vertex : {0u, 1000u, 17000u}) {
    const Vec3f tip = before.positions[seed_vertex];
    const Vec3f inward = -before.normals[seed_vertex].normalized();
    for (int stroke = 0; stroke < 10; ++stroke) {
      canvas.begin_stroke();
      canvas.paint(BrushPose::pointing(tip, inward));
      canvas.end_stroke();
    }
    test::expect_index_matches_rebuilt(canvas, seed_vertex, /*check_rays=*/false);
    const TopologyReport after = analyze_topology(mesh, build_topology(mesh));
    const TopologyReport start = analyze_topology(before, build_topology(before));
    EXPECT_EQ(after.nonmanifold_edges, start.nonmanifold_edges);
    EXPECT_EQ(after.boundary_edges, start.boundary_edges);
    EXPECT_EQ(after.degenerate_faces, start.degenerate_faces);
  }
  EXPECT_GT(mesh.vertex_count(), original + 200);
  while (canvas.can_undo()) canvas.undo();
  expect_bitwise_equal(mesh, before);
}

// Two planes, the lower one `gap` below the upper one: inside a tall brush but hidden behind the upper plane.
Mesh stacked_planes(int n, float spacing, float gap) {
  Mesh upper = scanpaint::test::grid_plane(n, n, spacing);
  const Mesh lower = scanpaint::test::grid_plane(n, n, spacing, Vec3f(0, 0, -gap));
  const auto offset = static_cast<std::uint32_t>(upper.vertex_count());
  upper.positions.insert(upper.positions.end(), lower.positions.begin(), lower.positions.end());
  for (Triangle t : lower.triangles) {
    for (std::uint32_t& v : t) v += offset;
    upper.triangles.push_back(t);
  }
  compute_vertex_normals(upper);
  return upper;
}

// Displacement with `visible` occlusion tests its rays against the faces near the brush (no commit of the
// ray index each sample). Two stacked planes: the lower one lies inside the brush but behind the upper one, so
// occlusion must keep it still while the upper one is pulled and split; and the result must be bit for bit
// the one the whole-mesh ray index gives.
TEST(Displace, VisibleOcclusionNearTheBrushEqualsTheWholeMeshIndex) {
  Mesh local_mesh = stacked_planes(24, 0.05f, 0.08f), global_mesh = stacked_planes(24, 0.05f, 0.08f);
  const std::size_t upper_vertices = local_mesh.vertex_count() / 2;
  // The tip stays well above the rising surface, so the lower plane stays hidden all along.
  Brush brush = displace_brush(0.32f, 0.004f, 1, 0.06f);
  brush.occlusion = Occlusion::visible;
  Canvas local(local_mesh, brush);
  CanvasOptions whole;
  whole.local_displacement_occlusion = false;
  Canvas global(global_mesh, brush, whole);
  const Mesh before = local_mesh;
  std::size_t splits = 0;
  for (int i = 0; i < 60; ++i) {
    const BrushPose pose =
        BrushPose::pointing(Vec3f(0.3f + 0.01f * static_cast<float>(i), 0.6f, 0.2f), Vec3f(0.1f, 0.05f, -1.0f).normalized());
    if (i == 30) {
      local.end_stroke();
      global.end_stroke();
    }
    local.paint(pose);
    global.paint(pose);
    splits += local.last_stats().splits;
    ASSERT_TRUE(test::same_bytes(local_mesh.positions, global_mesh.positions)) << "sample " << i;
    ASSERT_TRUE(local_mesh.triangles == global_mesh.triangles) << "sample " << i;
  }
  EXPECT_GT(splits, 50u);
  expect_bitwise_equal(local_mesh, global_mesh);
  // The upper plane rose; the lower one, inside the brush but hidden, never moved.
  float top = 0;
  for (std::size_t v = 0; v < upper_vertices; ++v) top = std::max(top, local_mesh.positions[v].z());
  EXPECT_GT(top, 0.02f);
  EXPECT_LT(top, 0.15f);
  for (std::size_t v = upper_vertices; v < before.vertex_count(); ++v)
    ASSERT_TRUE(same(local_mesh.positions[v], before.positions[v])) << "hidden vertex " << v << " moved";
  // Without the occlusion test the lower plane is pulled too (so the test above is not vacuous).
  Mesh open = stacked_planes(24, 0.05f, 0.08f);
  brush.occlusion = Occlusion::facing;
  Canvas facing(open, brush);
  for (int i = 0; i < 5; ++i) facing.paint(BrushPose::pointing(Vec3f(0.6f, 0.6f, 0.2f), Vec3f(0, 0, -1)));
  std::size_t lower_moved = 0;
  for (std::size_t v = upper_vertices; v < before.vertex_count(); ++v)
    lower_moved += same(open.positions[v], before.positions[v]) ? 0 : 1;
  EXPECT_GT(lower_moved, 10u);
  test::expect_index_matches_rebuilt(local, 9, /*check_rays=*/true);
}


// The same edits on two copies of a mesh: one canvas with the local occlusion index kept for the stroke, one
// with the whole mesh's ray index (the independent truth). After every step both meshes are compared bit for bit.
class TwinCanvases {
 public:
  TwinCanvases(const Mesh& mesh, const Brush& brush) : local_mesh_(mesh), whole_mesh_(mesh) {
    local_ = std::make_unique<Canvas>(local_mesh_, brush);
    CanvasOptions whole;
    whole.local_displacement_occlusion = false;
    whole_ = std::make_unique<Canvas>(whole_mesh_, brush, whole);
  }
  TwinCanvases(const TwinCanvases&) = delete;
  TwinCanvases& operator=(const TwinCanvases&) = delete;
  void paint(const BrushPose& pose) {
    local_->paint(pose);
    whole_->paint(pose);
  }
  void end_stroke() {
    local_->end_stroke();
    whole_->end_stroke();
  }
  void undo() {
    local_->undo();
    whole_->undo();
  }
  void redo() {
    local_->redo();
    whole_->redo();
  }
  ::testing::AssertionResult same() const {
    if (!test::same_bytes(local_mesh_.positions, whole_mesh_.positions))
      return ::testing::AssertionFailure() << "positions differ";
    if (!(local_mesh_.triangles == whole_mesh_.triangles)) return ::testing::AssertionFailure() << "triangles differ";
    if (!test::same_bytes(local_mesh_.normals, whole_mesh_.normals))
      return ::testing::AssertionFailure() << "normals differ";
    return ::testing::AssertionSuccess();
  }
  Canvas& local() { return *local_; }
  const Mesh& local_mesh() const { return local_mesh_; }

 private:
  Mesh local_mesh_, whole_mesh_;
  std::unique_ptr<Canvas> local_, whole_;
};

bool lower_plane_untouched(const Mesh& mesh, const Mesh& start) {
  for (std::size_t v = start.vertex_count() / 2; v < start.vertex_count(); ++v)
    if (!same(mesh.positions[v], start.positions[v])) return false;
  return true;
}

// A stroke that wanders and jumps sideways leaves the box the local index covers again and again: the index
// grows (builds the faces of the new area, drops blocks far behind) and still answers as the whole mesh's
// index, sample by sample; the hidden plane never moves.
TEST(Displace, VisibleOcclusionStrokeLeavingTheIndexedBoxEqualsTheWholeMeshIndex) {
  const Mesh start = stacked_planes(48, 0.05f, 0.08f);
  Brush brush = displace_brush(0.25f, 0.003f, 1, 0.07f);
  brush.occlusion = Occlusion::visible;
  TwinCanvases twins(start, brush);
  std::size_t grown = 0, splits = 0;
  for (int i = 0; i < 140; ++i) {
    const float s = static_cast<float>(i);
    // Slow along x, a sine across y, and every 17th sample a jump of a brush radius across.
    const float y = 1.1f + 0.45f * std::sin(0.11f * s) + ((i / 17) % 2 == 1 ? 0.25f : 0.0f);
    const Vec3f tip(0.3f + 0.012f * s, y, 0.22f);
    twins.paint(BrushPose::pointing(tip, Vec3f(0.15f * std::cos(0.2f * s), 0.1f, -1.0f).normalized()));
    if (i > 0 && twins.local().last_stats().occlusion_built > 0) ++grown;
    splits += twins.local().last_stats().splits;
    ASSERT_TRUE(twins.same()) << "sample " << i;
    ASSERT_GT(twins.local().last_stats().occlusion_faces, 0u) << "sample " << i;
  }
  EXPECT_GT(grown, 10u);
  EXPECT_GT(splits, 20u);
  twins.end_stroke();
  ASSERT_TRUE(twins.same());
  EXPECT_TRUE(lower_plane_untouched(twins.local_mesh(), start));
  test::expect_index_matches_rebuilt(twins.local(), 3, /*check_rays=*/true);
}

// A visible displacement must leave the program's parallelism alone: the local occlusion index's Embree device once
// had its own "threads=1", which with Embree's TBB tasking sets a process-wide tbb::global_control of one thread
// whenever no other Embree device is alive, so once the canvas (and its ray index) was gone every parallel loop of
// the program ran on one thread.
TEST(Displace, VisibleOcclusionLeavesTheProcessParallelismAlone) {
  const auto hardware = static_cast<std::size_t>(tbb::info::default_concurrency());
  if (hardware < 2) GTEST_SKIP() << "one hardware thread: nothing to limit";
  const auto allowed = [] { return tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism); };
  Mesh mesh = stacked_planes(24, 0.05f, 0.08f);
  {
    Brush brush = displace_brush(0.25f, 0.003f, 1, 0.07f);
    brush.occlusion = Occlusion::visible;
    Canvas canvas(mesh, brush);
    for (int i = 0; i < 4; ++i)
      canvas.paint(BrushPose::pointing(Vec3f(0.4f + 0.02f * static_cast<float>(i), 0.6f, 0.15f), Vec3f(0, 0, -1)));
    ASSERT_GT(canvas.last_stats().occlusion_faces, 0u);  // the local index served the rays
    EXPECT_GE(allowed(), hardware) << "while the canvas lives";
  }
  EXPECT_GE(allowed(), hardware) << "after the canvas is gone";
}

// A split limit below the plane's edge length: the stroke splits hundreds of edges, whose appended faces go to
// the index's fresh part and, past 512, into blocks; the answers stay those of the whole mesh's index.
TEST(Displace, VisibleOcclusionSplitHeavyStrokeEqualsTheWholeMeshIndex) {
  const Mesh start = stacked_planes(28, 0.05f, 0.08f);
  Brush brush = displace_brush(0.3f, 0.003f, 1, 0.04f);
  brush.occlusion = Occlusion::visible;
  TwinCanvases twins(start, brush);
  std::size_t splits = 0;
  for (int i = 0; i < 80; ++i) {
    const float s = static_cast<float>(i);
    const Vec3f tip(0.5f + 0.005f * s, 0.6f + 0.003f * s, 0.2f);
    twins.paint(BrushPose::pointing(tip, Vec3f(0.05f, -0.08f, -1.0f).normalized()));
    splits += twins.local().last_stats().splits;
    ASSERT_TRUE(twins.same()) << "sample " << i;
  }
  EXPECT_GT(splits, 400u);  // over 800 appended faces: the fresh part folds
  EXPECT_EQ(twins.local_mesh().face_count(), start.face_count() + 2 * splits);
  twins.end_stroke();
  ASSERT_TRUE(twins.same());
  EXPECT_TRUE(lower_plane_untouched(twins.local_mesh(), start));
}

// Undo and redo in the middle of strokes: the local index starts over with each stroke (undo ends the one in
// progress) and follows the mesh as undo and redo left it.
TEST(Displace, VisibleOcclusionWithUndoInTheMiddleEqualsTheWholeMeshIndex) {
  Mesh start = stacked_planes(32, 0.05f, 0.08f);
  start.ensure_colors();  // as the canvas gives them
  Brush brush = displace_brush(0.28f, 0.004f, 1, 0.065f);
  brush.occlusion = Occlusion::visible;
  TwinCanvases twins(start, brush);
  int sample = 0;
  const auto stroke = [&](int samples) {
    for (int i = 0; i < samples; ++i, ++sample) {
      const float s = static_cast<float>(sample);
      const Vec3f tip(0.4f + 0.02f * s, 0.7f + 0.3f * std::sin(0.3f * s), 0.25f);
      twins.paint(BrushPose::pointing(tip, Vec3f(0.0f, 0.1f, -1.0f).normalized()));
      ASSERT_TRUE(twins.same()) << "sample " << sample;
    }
  };
  stroke(15);
  twins.undo();  // ends the stroke, then undoes it
  ASSERT_TRUE(twins.same());
  stroke(12);
  twins.undo();
  twins.redo();
  ASSERT_TRUE(twins.same());
  stroke(12);  // a new stroke over the redone one
  twins.undo();
  twins.undo();
  ASSERT_TRUE(twins.same());
  twins.redo();
  stroke(10);
  twins.end_stroke();
  ASSERT_TRUE(twins.same());
  EXPECT_GT(twins.local_mesh().face_count(), start.face_count());
  while (twins.local().can_undo()) twins.undo();
  ASSERT_TRUE(twins.same());
  expect_bitwise_equal(twins.local_mesh(), start);
}

// Ridges seen at a slant: each ridge hides part of the next valley from the tip, so many of the rays (traced in
// packets against the local index) are blocked, and which ones changes as the ridges are pulled up and split.
// Each sample must leave the mesh bit for bit as the whole mesh's index (one ray at a time) does.
TEST(Displace, VisibleOcclusionOverRidgesEqualsTheWholeMeshIndex) {
  // Ridges 0.2 high every 0.3 (slopes up to 2:1); the tip skims 0.13 above the middle, pointing 50 degrees off
  // the vertical across them: a ray to a valley vertex one ridge away passes below the crest between.
  Mesh start = scanpaint::test::grid_plane(44, 44, 0.05f);  // 2.2 x 2.2
  for (Vec3f& p : start.positions) p.z() = 0.1f * std::sin(p.x() * 2.0f * 3.14159265f / 0.3f);
  compute_vertex_normals(start);
  Brush brush = displace_brush(0.45f, 0.004f, 1, 0.14f);
  brush.occlusion = Occlusion::visible;
  TwinCanvases twins(start, brush);
  std::size_t rays = 0, moved = 0, splits = 0;
  for (int i = 0; i < 80; ++i) {
    const float s = static_cast<float>(i);
    if (i == 40) twins.end_stroke();
    const Vec3f tip(0.5f + 0.014f * s, 0.8f + 0.2f * std::sin(0.15f * s), 0.13f);
    twins.paint(BrushPose::pointing(tip, Vec3f(1.0f, 0.05f, -0.8f).normalized()));
    rays += twins.local().last_stats().rays;
    moved += twins.local().last_stats().painted;
    splits += twins.local().last_stats().splits;
    ASSERT_TRUE(twins.same()) << "sample " << i;
  }
  // Blocked rays, and open ones: the comparison is not vacuous either way.
  EXPECT_GT(rays - moved, rays / 20) << rays << " rays, " << moved << " moved";
  EXPECT_GT(moved, rays / 4) << rays << " rays, " << moved << " moved";
  EXPECT_GT(splits, 5u);
  twins.end_stroke();
  ASSERT_TRUE(twins.same());
}

// Found by the paint soak: a displacement stroke that split edges, undone; then a brush that paints lighting
// coefficients gives the mesh their arrays; redo appended the split vertices from a tail without coefficients
// and was refused ("undo delta: appended materials do not match the mesh"). They now get the defaults.
TEST(Displace, RedoAfterCoefficientsAppearedAppendsDefaultCoefficients) {
  Mesh mesh = scanpaint::test::icosphere(3);
  Brush brush = displace_brush(0.5f, 0.04f, 1, 0.2f);
  brush.occlusion = Occlusion::none;
  Canvas canvas(mesh, brush);
  ASSERT_FALSE(mesh.has_materials());
  pull_cap(canvas, 20);
  const Mesh pulled = mesh;
  ASSERT_GT(pulled.vertex_count(), scanpaint::test::icosphere(3).vertex_count());
  canvas.undo();
  Brush gloss;
  gloss.shape.radius = 0.3f;
  gloss.channels.color = false;
  gloss.channels.specular = true;
  canvas.set_brush(gloss);
  ASSERT_TRUE(mesh.has_materials());
  ASSERT_NO_THROW(canvas.redo());
  ASSERT_EQ(mesh.vertex_count(), pulled.vertex_count());
  ASSERT_EQ(mesh.materials.size(), mesh.vertex_count());
  for (const Material& m : mesh.materials) EXPECT_EQ(m, kDefaultMaterial);
  EXPECT_TRUE(test::same_bytes(mesh.positions, pulled.positions));
  EXPECT_TRUE(mesh.triangles == pulled.triangles);
  canvas.paint(BrushPose::pointing(Vec3f(0, 0, 1.6f), Vec3f(0, 0, -1)));
  canvas.end_stroke();
  canvas.undo();
  canvas.undo();
  EXPECT_EQ(mesh.vertex_count(), scanpaint::test::icosphere(3).vertex_count());
  test::expect_index_matches_rebuilt(canvas, 11, /*check_rays=*/false);
}

}  // namespace
}  // namespace scanpaint::paint
