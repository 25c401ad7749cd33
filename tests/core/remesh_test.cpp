#include "core/remesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "core/topology.h"
#include "support/test_meshes.h"
#include "support/textured_meshes.h"

namespace scanpaint {
namespace {

using Edge = std::pair<std::uint32_t, std::uint32_t>;

// Brute-force directed and undirected edge uses, straight from the triangles.
std::map<Edge, int> undirected_uses(const Mesh& m) {
  std::map<Edge, int> uses;
  for (const Triangle& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
  return uses;
}

// Manifold with consistent orientation: every edge on one or two faces, each directed edge at most once,
// and the count of boundary edges as given.
void expect_oriented_manifold(const Mesh& m, std::size_t boundary_edges) {
  std::map<Edge, int> directed;
  for (const Triangle& t : m.triangles) {
    ASSERT_NE(t[0], t[1]);
    ASSERT_NE(t[1], t[2]);
    ASSERT_NE(t[2], t[0]);
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [e, n] : directed) EXPECT_EQ(n, 1) << "directed edge " << e.first << "-" << e.second;
  std::size_t boundary = 0;
  for (const auto& [e, n] : undirected_uses(m)) {
    EXPECT_LE(n, 2) << "edge " << e.first << "-" << e.second;
    if (n == 1) ++boundary;
  }
  EXPECT_EQ(boundary, boundary_edges);
}

// The editable topology answers as one built from scratch (rows by brute force from the triangles).
void expect_topology_matches(const Mesh& m, const EditableTopology& topology) {
  ASSERT_EQ(topology.vertex_count(), m.vertex_count());
  std::vector<std::set<std::uint32_t>> faces(m.vertex_count()), neighbours(m.vertex_count());
  for (std::uint32_t f = 0; f < m.face_count(); ++f)
    for (const std::uint32_t v : m.triangles[f]) {
      faces[v].insert(f);
      for (const std::uint32_t w : m.triangles[f])
        if (w != v) neighbours[v].insert(w);
    }
  for (std::uint32_t v = 0; v < m.vertex_count(); ++v) {
    const auto fr = topology.faces(v), nr = topology.neighbours(v);
    EXPECT_TRUE(std::equal(fr.begin(), fr.end(), faces[v].begin(), faces[v].end())) << "faces of " << v;
    EXPECT_TRUE(std::equal(nr.begin(), nr.end(), neighbours[v].begin(), neighbours[v].end())) << "ring of " << v;
  }
}

double longest_edge(const Mesh& m, const std::function<bool(const Edge&)>& counted = {}) {
  double longest = 0;
  for (const auto& [e, n] : undirected_uses(m))
    if (!counted || counted(e))
      longest = std::max(longest, (m.positions[e.first] - m.positions[e.second]).cast<double>().norm());
  return longest;
}

double area(const Mesh& m) {
  double sum = 0;
  for (const Triangle& t : m.triangles) sum += 0.5 * face_normal_weighted(m, t).cast<double>().norm();
  return sum;
}

// Euler characteristic V - E + F over the vertices the faces use.
long euler(const Mesh& m) {
  std::set<std::uint32_t> used;
  for (const Triangle& t : m.triangles) used.insert(t.begin(), t.end());
  return static_cast<long>(used.size()) - static_cast<long>(undirected_uses(m).size()) +
         static_cast<long>(m.face_count());
}

std::vector<std::uint32_t> all_vertices(const Mesh& m) {
  std::vector<std::uint32_t> v(m.vertex_count());
  for (std::uint32_t i = 0; i < v.size(); ++i) v[i] = i;
  return v;
}

// Two triangles (0,1,2) and (0,2,3) on the unit square: the diagonal 0-2 is the longest edge.
Mesh unit_square() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.normals.assign(4, Vec3f::UnitZ());
  m.colors = {{0, 0, 0, 255}, {10, 20, 30, 255}, {255, 101, 3, 0}, {1, 1, 1, 1}};
  m.materials = {{0, 0}, {9, 9}, {10, 255}, {4, 4}};
  return m;
}

TEST(SplitEdge, SplitsBothFacesKeepingOrientationAndAveragingAttributes) {
  Mesh m = unit_square();
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  const std::uint32_t v = split_edge(m, topology, 2, 0, /*interpolate_normal=*/true, record, scratch);
  ASSERT_EQ(v, 4u);
  ASSERT_EQ(m.vertex_count(), 5u);
  ASSERT_EQ(m.face_count(), 4u);
  EXPECT_EQ(m.positions[4], Vec3f(0.5f, 0.5f, 0.0f));
  EXPECT_EQ(m.normals[4], Vec3f::UnitZ());
  // Rounded means of vertex 0 and 2.
  EXPECT_EQ(m.colors[4].r, 128);
  EXPECT_EQ(m.colors[4].g, 51);
  EXPECT_EQ(m.colors[4].b, 2);
  EXPECT_EQ(m.colors[4].a, 128);
  EXPECT_EQ(m.materials[4].specular, 5);
  EXPECT_EQ(m.materials[4].shininess, 128);
  for (const Triangle& t : m.triangles) EXPECT_GT(face_normal_weighted(m, t).z(), 0.0f);
  EXPECT_NEAR(area(m), 1.0, 1e-6);
  expect_oriented_manifold(m, 4);
  expect_topology_matches(m, topology);
  // The record: each rewritten face with its triangle before, each appended face.
  ASSERT_EQ(record.faces.size(), 4u);
  EXPECT_EQ(record.faces[0].face, 0u);
  EXPECT_EQ(record.faces[0].before, (Triangle{0, 1, 2}));
  EXPECT_EQ(record.faces[1].face, 2u);
  EXPECT_FALSE(record.faces[1].before);
  EXPECT_EQ(record.faces[2].face, 1u);
  EXPECT_EQ(record.faces[2].before, (Triangle{0, 2, 3}));
  EXPECT_EQ(record.faces[3].face, 3u);
  EXPECT_FALSE(record.faces[3].before);
}

TEST(SplitEdge, ZeroNormalWhenNotInterpolated) {
  Mesh m = unit_square();
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  split_edge(m, topology, 0, 1, /*interpolate_normal=*/false, record, scratch);
  EXPECT_EQ(m.normals.back(), Vec3f::Zero());
  // A boundary edge: one face split.
  EXPECT_EQ(m.face_count(), 3u);
  expect_oriented_manifold(m, 5);
}

TEST(SplitLongEdges, EveryEdgeOfAGridEndsBelowTheBound) {
  Mesh m = test::grid_plane(6, 5, 1.0f);
  test::randomize_colors(m, 7);
  const Mesh before = m;
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  const EdgeSplitOptions options{.max_edge_length = 0.3f, .max_splits = 1u << 20, .interpolate_normals = true};
  const std::size_t splits = split_edges_at(m, topology, all_vertices(m), options, {}, record, scratch);
  EXPECT_EQ(record.splits, splits);
  EXPECT_EQ(record.vertices_before, before.vertex_count());
  EXPECT_EQ(record.faces_before, before.face_count());
  // Every split adds one vertex.
  EXPECT_EQ(m.vertex_count(), before.vertex_count() + splits);
  EXPECT_LE(longest_edge(m), 0.3 + 1e-6);
  EXPECT_NO_THROW(m.validate());
  // Original vertices keep their indices, positions and colours.
  for (std::uint32_t v = 0; v < before.vertex_count(); ++v) {
    EXPECT_EQ(m.positions[v], before.positions[v]);
    EXPECT_EQ(m.colors[v].r, before.colors[v].r);
  }
  for (std::size_t v = before.vertex_count(); v < m.vertex_count(); ++v) EXPECT_EQ(m.positions[v].z(), 0.0f);
  EXPECT_NEAR(area(m), 30.0, 1e-4);
  // The boundary of the 6x5 square stays one loop; its length (22) is cut into edges of at most 0.3.
  std::size_t boundary = 0;
  for (const auto& [e, n] : undirected_uses(m)) boundary += n == 1;
  EXPECT_GE(boundary, static_cast<std::size_t>(std::ceil(22.0 / 0.3)));
  expect_oriented_manifold(m, boundary);
  EXPECT_EQ(euler(m), 1);
  expect_topology_matches(m, topology);
}

TEST(SplitLongEdges, ClosedSurfaceStaysClosedWithItsEulerCharacteristic) {
  Mesh m = test::icosphere(1);
  const std::size_t v0 = m.vertex_count();
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  const EdgeSplitOptions options{.max_edge_length = 0.2f, .max_splits = 1u << 20, .interpolate_normals = false};
  split_edges_at(m, topology, all_vertices(m), options, {}, record, scratch);
  EXPECT_GT(m.vertex_count(), v0);
  EXPECT_LE(longest_edge(m), 0.2 + 1e-6);
  expect_oriented_manifold(m, 0);
  EXPECT_EQ(euler(m), 2);
  expect_topology_matches(m, topology);
}

TEST(SplitLongEdges, RespectsTheCapAndLeavesTheRestForTheNextCall) {
  Mesh m = test::grid_plane(4, 4, 1.0f);
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  EdgeSplitOptions options{.max_edge_length = 0.4f, .max_splits = 5, .interpolate_normals = true};
  EXPECT_EQ(split_edges_at(m, topology, all_vertices(m), options, {}, record, scratch), 5u);
  EXPECT_EQ(m.vertex_count(), 25u + 5u);
  EXPECT_GT(longest_edge(m), 0.4);
  options.max_splits = 1u << 20;
  split_edges_at(m, topology, all_vertices(m), options, {}, record, scratch);
  EXPECT_LE(longest_edge(m), 0.4 + 1e-6);
  expect_topology_matches(m, topology);
}

TEST(SplitLongEdges, SeedsNameTheEdgesToStartFromAndShortOnesAreLeft) {
  Mesh m = unit_square();
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  // 0-1 (length 1) is short for a bound of 1.2; 0-2 (sqrt 2) is long; 1-3 is no edge; 2-2 no edge either.
  const std::vector<Edge> seeds = {{0, 1}, {1, 3}, {2, 2}, {2, 0}, {0, 2}};
  const EdgeSplitOptions options{.max_edge_length = 1.2f, .max_splits = 100, .interpolate_normals = true};
  EXPECT_EQ(split_long_edges(m, topology, seeds, options, {}, record, scratch), 1u);
  EXPECT_EQ(m.positions[4], Vec3f(0.5f, 0.5f, 0.0f));
  EXPECT_THROW(split_long_edges(m, topology, seeds, EdgeSplitOptions{}, {}, record, scratch), std::invalid_argument);
}

TEST(SplitLongEdges, LongestEdgeBisectionKeepsAnglesBoundedBelow) {
  // A thin triangle fan: bisecting the longest edge first never makes angles much smaller than the input's.
  Mesh m = test::grid_plane(3, 3, 1.0f);
  for (Vec3f& p : m.positions) p.x() *= 3.0f;  // cells of 3 x 1: smallest angle atan(1/3) = 18.4 degrees
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  const EdgeSplitOptions options{.max_edge_length = 0.25f, .max_splits = 1u << 20, .interpolate_normals = true};
  split_edges_at(m, topology, all_vertices(m), options, {}, record, scratch);
  double smallest = 180;
  for (const Triangle& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = m.positions[t[k]].cast<double>();
      const Eigen::Vector3d u = m.positions[t[(k + 1) % 3]].cast<double>() - p;
      const Eigen::Vector3d w = m.positions[t[(k + 2) % 3]].cast<double>() - p;
      smallest = std::min(smallest, std::atan2(u.cross(w).norm(), u.dot(w)) * 180.0 / 3.14159265358979323846);
    }
  // Newest-vertex bisection of a triangle at most halves its smallest angle (Rivara); the bound used here is
  // that, against the input's 18.4 degrees.
  EXPECT_GT(smallest, 18.4 / 2.0);
  EXPECT_LE(longest_edge(m), 0.25 + 1e-6);
}

TEST(RefineAround, SplitsEveryEdgeTouchingTheRegionAndLeavesFarFacesAlone) {
  Mesh m = test::grid_plane(10, 10, 1.0f);
  const Mesh before = m;
  EditableTopology topology(build_topology(m));
  const auto in_region = [&](std::uint32_t v) {
    const Vec3f& p = m.positions[v];
    return p.x() >= 3.5f && p.x() <= 6.5f && p.y() >= 3.5f && p.y() <= 6.5f;
  };
  std::vector<std::uint32_t> region;
  for (std::uint32_t v = 0; v < m.vertex_count(); ++v)
    if (in_region(v)) region.push_back(v);
  ASSERT_EQ(region.size(), 9u);
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  const EdgeSplitOptions options{.max_edge_length = 0.3f, .max_splits = 1u << 20, .interpolate_normals = true};
  const EdgeEligible eligible = [&](std::uint32_t a, std::uint32_t b) { return in_region(a) || in_region(b); };
  EXPECT_GT(refine_around(m, topology, region, options, eligible, record, scratch), 0u);
  // Every edge with an end in the region is below the bound (the seeds are all their faces' edges, and each
  // new edge at a new vertex in the region, or reaching one, is eligible).
  EXPECT_LE(longest_edge(m, [&](const Edge& e) { return in_region(e.first) || in_region(e.second); }), 0.3 + 1e-6);
  // The grid's far corner cells (beyond the longest-edge propagation's reach) are untouched.
  for (std::uint32_t f = 0; f < before.face_count(); ++f) {
    bool far = true;
    for (const std::uint32_t v : before.triangles[f]) far &= before.positions[v].x() < 1.5f || before.positions[v].x() > 8.5f;
    if (far) {
      EXPECT_EQ(m.triangles[f], before.triangles[f]) << "face " << f;
    }
  }
  for (std::uint32_t v = 0; v < before.vertex_count(); ++v) EXPECT_EQ(m.positions[v], before.positions[v]);
  EXPECT_NEAR(area(m), 100.0, 1e-3);
  std::size_t boundary = 0;
  for (const auto& [e, n] : undirected_uses(m)) boundary += n == 1;
  expect_oriented_manifold(m, boundary);
  expect_topology_matches(m, topology);
}

TEST(RefineAround, SameAsSplitLongEdgesOnTheRegionsFaceEdges) {
  // refine_around is split_long_edges seeded with the region's faces' edges in order: bit for bit the same.
  Mesh a = test::grid_plane(5, 5, 1.0f), b = a;
  EditableTopology ta(build_topology(a)), tb(build_topology(b));
  const std::vector<std::uint32_t> region = {7, 8, 14};
  std::vector<Edge> seeds;
  for (const std::uint32_t v : region)
    for (const std::uint32_t f : tb.faces(v))
      for (int k = 0; k < 3; ++k) seeds.push_back({b.triangles[f][k], b.triangles[f][(k + 1) % 3]});
  EdgeSplitRecord ra, rb;
  EdgeSplitScratch scratch;
  const EdgeSplitOptions options{.max_edge_length = 0.35f, .max_splits = 1u << 20, .interpolate_normals = true};
  refine_around(a, ta, region, options, {}, ra, scratch);
  split_long_edges(b, tb, seeds, options, {}, rb, scratch);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(ra.splits, rb.splits);
}

}  // namespace
}  // namespace scanpaint

namespace scanpaint {
namespace {

// The UV of a point of the textured cube from the affine map of the cube side it lies on (each side is one
// atlas square, so its two triangles share one map): the truth split faces' UVs must keep.
Vec2f cube_uv_at(const Mesh& cube, std::size_t side, const Vec3f& p) {
  const std::size_t f0 = 2 * side, f1 = 2 * side + 1;  // quad (v0 v1 v2) + (v0 v2 v3)
  const Vec3f p0 = cube.positions[cube.triangles[f0][0]], p1 = cube.positions[cube.triangles[f0][1]],
              p3 = cube.positions[cube.triangles[f1][2]];
  const Vec2f t0 = test::corner_uv(cube, f0, 0), t1 = test::corner_uv(cube, f0, 1), t3 = test::corner_uv(cube, f1, 2);
  const float s = (p - p0).dot(p1 - p0) / (p1 - p0).squaredNorm();
  const float t = (p - p0).dot(p3 - p0) / (p3 - p0).squaredNorm();
  return t0 + s * (t1 - t0) + t * (t3 - t0);
}

std::size_t cube_side(const Mesh& cube, const Mesh& m, std::size_t f) {
  const Vec3f n = face_normal_weighted(m, m.triangles[f]).normalized();
  for (std::size_t side = 0; side < 6; ++side)
    if (face_normal_weighted(cube, cube.triangles[2 * side]).normalized().dot(n) > 0.99f) return side;
  return 6;
}

TEST(SplitEdgeTextured, ASeamEdgeGetsOneNewUvPerSideAndAnInnerEdgeOne) {
  const Mesh cube = test::textured_cube();
  Mesh m = cube;
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  // Edge (0, 1) joins the -z side (texture 0) and the -y side (texture 0) of different atlas squares.
  split_edge(m, topology, 0, 1, true, record, scratch);
  ASSERT_NO_THROW(m.validate());
  EXPECT_EQ(m.uvs.size(), cube.uvs.size() + 2);
  // Edge (0, 2) is the -z side's diagonal, inside one square: one new UV for both faces.
  const std::size_t before = m.uvs.size();
  split_edge(m, topology, 0, 2, true, record, scratch);
  ASSERT_NO_THROW(m.validate());
  EXPECT_EQ(m.uvs.size(), before + 1);
  ASSERT_EQ(m.face_textures.size(), m.face_count());
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const std::size_t side = cube_side(cube, m, f);
    ASSERT_LT(side, 6u);
    EXPECT_EQ(m.face_texture(f), cube.face_texture(2 * side)) << "face " << f;
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_LT((test::corner_uv(m, f, k) - cube_uv_at(cube, side, m.positions[m.triangles[f][k]])).norm(), 1e-6f)
          << "face " << f << " corner " << k;
  }
}

TEST(SplitEdgeTextured, LongEdgeSplittingKeepsEveryCornerOnItsSidesTextureMap) {
  const Mesh cube = test::textured_cube();
  Mesh m = cube;
  EditableTopology topology(build_topology(m));
  EdgeSplitRecord record;
  EdgeSplitScratch scratch;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> seeds;
  for (const Triangle& t : m.triangles)
    for (int k = 0; k < 3; ++k) seeds.emplace_back(t[k], t[(k + 1) % 3]);
  EdgeSplitOptions options;
  options.max_edge_length = 0.3f;
  EXPECT_GT(split_long_edges(m, topology, seeds, options, {}, record, scratch), 30u);
  ASSERT_NO_THROW(m.validate());
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const std::size_t side = cube_side(cube, m, f);
    ASSERT_LT(side, 6u);
    EXPECT_EQ(m.face_texture(f), cube.face_texture(2 * side));
    for (std::size_t k = 0; k < 3; ++k)
      ASSERT_LT((test::corner_uv(m, f, k) - cube_uv_at(cube, side, m.positions[m.triangles[f][k]])).norm(), 1e-5f)
          << "face " << f << " corner " << k;
  }
}

}  // namespace
}  // namespace scanpaint
