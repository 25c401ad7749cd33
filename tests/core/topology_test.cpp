#include "core/topology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "core/subdivide.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

// Brute-force edge → face-use counts, straight from the triangles.
std::map<std::pair<std::uint32_t, std::uint32_t>, int> edge_uses(const Mesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const auto& t : m.triangles) {
    std::set<std::pair<std::uint32_t, std::uint32_t>> in_face;
    for (int k = 0; k < 3; ++k) {
      auto e = std::minmax(t[k], t[(k + 1) % 3]);
      if (e.first != e.second) in_face.insert({e.first, e.second});
    }
    for (auto e : in_face) ++uses[e];
  }
  return uses;
}

void expect_adjacency_matches_brute_force(const Mesh& m) {
  const Topology topo = build_topology(m);
  ASSERT_EQ(topo.vertex_faces.rows(), m.vertex_count());
  ASSERT_EQ(topo.vertex_vertices.rows(), m.vertex_count());
  std::vector<std::set<std::uint32_t>> faces(m.vertex_count()), neighbours(m.vertex_count());
  for (std::uint32_t f = 0; f < m.face_count(); ++f)
    for (auto v : m.triangles[f]) {
      faces[v].insert(f);
      for (auto w : m.triangles[f])
        if (w != v) neighbours[v].insert(w);
    }
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    auto vf = topo.vertex_faces.row(v);
    auto vv = topo.vertex_vertices.row(v);
    EXPECT_EQ(std::vector<std::uint32_t>(vf.begin(), vf.end()),
              std::vector<std::uint32_t>(faces[v].begin(), faces[v].end()))
        << "vertex " << v;
    EXPECT_EQ(std::vector<std::uint32_t>(vv.begin(), vv.end()),
              std::vector<std::uint32_t>(neighbours[v].begin(), neighbours[v].end()))
        << "vertex " << v;
  }
}

TEST(Topology, AdjacencyMatchesBruteForce) {
  expect_adjacency_matches_brute_force(test::tetrahedron());
  expect_adjacency_matches_brute_force(test::icosphere(2));
  expect_adjacency_matches_brute_force(test::bowtie_and_fan());
  // A random soup with repeated vertices in faces and unreferenced vertices.
  Mesh soup;
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> pick(0, 49);
  soup.positions.resize(60, Vec3f::Zero());
  for (int i = 0; i < 200; ++i) soup.triangles.push_back({pick(rng), pick(rng), pick(rng)});
  expect_adjacency_matches_brute_force(soup);
}

TEST(Topology, TetrahedronIsClosedManifold) {
  const Mesh m = test::tetrahedron();
  const TopologyReport r = analyze_topology(m, build_topology(m));
  EXPECT_EQ(r.vertices, 4u);
  EXPECT_EQ(r.faces, 4u);
  EXPECT_EQ(r.edges, 6u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.degenerate_faces, 0u);
  EXPECT_EQ(r.duplicate_faces, 0u);
  EXPECT_EQ(r.components_with_faces, 1u);
  EXPECT_EQ(r.unreferenced_vertices, 0u);
}

TEST(Topology, OpenConeHasBoundaryRing) {
  const Mesh m = test::open_cone(12);
  const TopologyReport r = analyze_topology(m, build_topology(m));
  EXPECT_EQ(r.edges, 24u);
  EXPECT_EQ(r.boundary_edges, 12u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.components_with_faces, 1u);
}

TEST(Topology, TwoComponents) {
  const Mesh m = test::two_components();
  const Topology topo = build_topology(m);
  const Components c = connected_components(m, topo);
  EXPECT_EQ(c.count, 2u);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(c.label[v], 0u);
  for (int v = 4; v < 8; ++v) EXPECT_EQ(c.label[v], 1u);
  EXPECT_EQ(analyze_topology(m, topo).components_with_faces, 2u);
}

TEST(Topology, BowtieAndFanAreReportedNotRejected) {
  const Mesh m = test::bowtie_and_fan();
  const TopologyReport r = analyze_topology(m, build_topology(m));
  EXPECT_EQ(r.nonmanifold_edges, 1u);  // edge (5, 6) is used by three faces
  // Bowtie: 6 boundary edges; fan: 6 apex edges, each used once.
  EXPECT_EQ(r.boundary_edges, 12u);
  EXPECT_EQ(r.components_with_faces, 2u);  // the bowtie joins at vertex 0
}

TEST(Topology, IsolatedDegenerateAndDuplicateFaces) {
  Mesh m = test::tetrahedron();
  m.positions.push_back({5, 5, 5});  // isolated vertex 4
  m.positions.push_back({6, 6, 6});  // isolated vertex 5
  m.positions.push_back({0.5f, 0.5f, 0.5f});  // 6: collinear with 0... used for a zero-area face below
  m.triangles.push_back({2, 1, 0});  // same vertices as face 0 (reversed): a duplicate
  m.triangles.push_back({0, 0, 1});  // repeats a vertex: degenerate
  m.positions.push_back({2, 2, 2});  // 7
  m.triangles.push_back({0, 6, 7});  // (1,1,1), (.5,.5,.5), (2,2,2) are collinear: zero area
  const TopologyReport r = analyze_topology(m, build_topology(m));
  EXPECT_EQ(r.unreferenced_vertices, 2u);
  EXPECT_EQ(r.duplicate_faces, 1u);
  EXPECT_EQ(r.degenerate_faces, 2u);
  EXPECT_EQ(r.components, 3u);  // the tetrahedron with its extras, plus two isolated vertices
  EXPECT_EQ(r.components_with_faces, 1u);
}

TEST(Topology, EdgeCountsMatchBruteForceOnSubdividedMesh) {
  Mesh m = subdivide_midpoint(test::open_cone(7), 2);
  m.triangles.push_back(m.triangles[3]);  // a duplicate makes its three edges non-manifold or not
  const auto uses = edge_uses(m);
  std::size_t boundary = 0, nonmanifold = 0;
  for (auto& [e, n] : uses) {
    boundary += n == 1;
    nonmanifold += n >= 3;
  }
  const TopologyReport r = analyze_topology(m, build_topology(m));
  EXPECT_EQ(r.edges, uses.size());
  EXPECT_EQ(r.boundary_edges, boundary);
  EXPECT_EQ(r.nonmanifold_edges, nonmanifold);
}

}  // namespace
}  // namespace scanpaint
