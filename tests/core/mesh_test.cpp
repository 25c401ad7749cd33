#include "core/mesh.h"

#include <gtest/gtest.h>

#include "core/errors.h"
#include "core/topology.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

TEST(Mesh, NormalsOfTetrahedronPointAwayFromCentre) {
  Mesh m = test::tetrahedron();
  compute_vertex_normals(m);
  ASSERT_EQ(m.normals.size(), 4u);
  // Regular tetrahedron centred at the origin: each vertex normal is the direction of the vertex.
  for (std::size_t v = 0; v < 4; ++v) {
    EXPECT_NEAR(m.normals[v].dot(m.positions[v].normalized()), 1.0f, 1e-5f) << v;
  }
}

TEST(Mesh, NormalsAreAreaWeighted) {
  // Vertex 0 is shared by a big triangle facing +z and a small one facing +x.
  Mesh m;
  m.positions = {{0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {0, 0, 1}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  compute_vertex_normals(m);
  // Twice-area normals: (0, 0, 16) for the big face and (1, 0, 0) for the small one.
  const Vec3f truth = Vec3f(1, 0, 16).normalized();
  const Vec3f unweighted = Vec3f(1, 0, 1).normalized();
  EXPECT_NEAR((m.normals[0] - truth).norm(), 0.0f, 1e-6f);
  EXPECT_GT((m.normals[0] - unweighted).norm(), 1e-2f);
}

TEST(Mesh, PartialNormalUpdateMatchesFullRecompute) {
  Mesh m = test::icosphere(3);
  compute_vertex_normals(m);
  const Topology topo = build_topology(m);
  // Move a few vertices, update only those and their neighbours.
  std::vector<std::uint32_t> moved = {5, 17, 100};
  for (auto v : moved) m.positions[v] *= 1.2f;
  std::vector<std::uint32_t> touched = moved;
  for (auto v : moved)
    for (auto w : topo.vertex_vertices.row(v)) touched.push_back(w);
  update_vertex_normals(m, topo.vertex_faces, touched);
  Mesh full = m;
  compute_vertex_normals(full);
  for (std::size_t v = 0; v < m.vertex_count(); ++v) EXPECT_NEAR((m.normals[v] - full.normals[v]).norm(), 0.0f, 1e-6f) << v;
}

TEST(Mesh, ValidateRejectsBadIndexAndNaN) {
  Mesh m = test::tetrahedron();
  EXPECT_NO_THROW(m.validate());
  m.triangles.push_back({0, 1, 9});
  EXPECT_THROW(m.validate(), InvalidInput);
  m = test::tetrahedron();
  m.positions[2].y() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(m.validate(), InvalidInput);
  m = test::tetrahedron();
  m.colors.resize(3);
  EXPECT_THROW(m.validate(), InvalidInput);
}

TEST(Mesh, CountsUnreferencedVertices) {
  Mesh m = test::tetrahedron();
  m.positions.push_back({9, 9, 9});
  m.positions.insert(m.positions.begin(), {8, 8, 8});
  for (auto& t : m.triangles)
    for (auto& v : t) ++v;
  EXPECT_EQ(count_unreferenced_vertices(m), 2u);
}

TEST(Mesh, EnsureColorsKeepsExisting) {
  Mesh m = test::tetrahedron();
  m.ensure_colors({1, 2, 3, 4});
  EXPECT_EQ(m.colors[3], (Rgba8{1, 2, 3, 4}));
  m.colors[0] = {9, 9, 9, 9};
  m.ensure_colors({5, 5, 5, 5});
  EXPECT_EQ(m.colors[0], (Rgba8{9, 9, 9, 9}));
}

}  // namespace
}  // namespace scanpaint
