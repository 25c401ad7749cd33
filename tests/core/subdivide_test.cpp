#include "core/subdivide.h"

#include <gtest/gtest.h>

#include <map>

#include "core/errors.h"
#include "support/test_meshes.h"
#include "support/textured_meshes.h"

namespace scanpaint {
namespace {

TEST(Subdivide, CountsFollowEulerOnClosedMesh) {
  const Mesh ico = test::icosphere(0);  // 12 vertices, 20 faces, 30 edges
  const Mesh once = subdivide_midpoint(ico, 1);
  EXPECT_EQ(once.vertex_count(), 12u + 30u);
  EXPECT_EQ(once.face_count(), 80u);
  const Mesh twice = subdivide_midpoint(ico, 2);
  EXPECT_EQ(twice.vertex_count(), 42u + 120u);
  EXPECT_EQ(twice.face_count(), 320u);
}

TEST(Subdivide, KeepsOriginalVerticesAndAppendsMidpoints) {
  Mesh m = test::open_cone(5);
  m.positions.push_back({7, 7, 7});  // unreferenced, must survive at its index
  const Mesh s = subdivide_midpoint(m, 1);
  for (std::size_t v = 0; v < m.vertex_count(); ++v) EXPECT_EQ(s.positions[v], m.positions[v]);
  // Every new vertex is the midpoint of an edge of the original.
  std::map<std::pair<std::uint32_t, std::uint32_t>, Vec3f> mids;
  for (auto t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      auto e = std::minmax(t[k], t[(k + 1) % 3]);
      mids[{e.first, e.second}] = 0.5f * (m.positions[e.first] + m.positions[e.second]);
    }
  ASSERT_EQ(s.vertex_count(), m.vertex_count() + mids.size());
  for (std::size_t v = m.vertex_count(); v < s.vertex_count(); ++v) {
    bool found = false;
    for (auto& [e, p] : mids) found = found || p == s.positions[v];
    EXPECT_TRUE(found) << v;
  }
  // Orientation kept: all face normals of the cone still point up-and-out (positive z component).
  for (auto t : s.triangles) EXPECT_GT(face_normal_weighted(s, t).z(), 0.0f);
}

TEST(Subdivide, InterpolatesColoursAndCoefficients) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  m.colors = {{0, 0, 0, 255}, {255, 100, 10, 255}, {20, 40, 60, 0}};
  m.materials = {{0, 10}, {200, 30}, {100, 255}};
  const Mesh s = subdivide_midpoint(m, 1);
  ASSERT_EQ(s.vertex_count(), 6u);
  for (std::size_t v = 3; v < 6; ++v) {
    // Find the edge whose midpoint this is.
    for (auto [a, b] : {std::pair{0, 1}, {1, 2}, {0, 2}}) {
      if (s.positions[v] != 0.5f * (m.positions[a] + m.positions[b])) continue;
      auto mean = [](int x, int y) { return static_cast<std::uint8_t>((x + y + 1) / 2); };
      EXPECT_EQ(s.colors[v].r, mean(m.colors[a].r, m.colors[b].r));
      EXPECT_EQ(s.colors[v].g, mean(m.colors[a].g, m.colors[b].g));
      EXPECT_EQ(s.colors[v].b, mean(m.colors[a].b, m.colors[b].b));
      EXPECT_EQ(s.colors[v].a, mean(m.colors[a].a, m.colors[b].a));
      EXPECT_EQ(s.materials[v].specular, mean(m.materials[a].specular, m.materials[b].specular));
      EXPECT_EQ(s.materials[v].shininess, mean(m.materials[a].shininess, m.materials[b].shininess));
    }
  }
}

TEST(Subdivide, AreaIsPreservedOnFlatMesh) {
  const Mesh g = test::grid_plane(3, 2, 0.5f);
  const Mesh s = subdivide_midpoint(g, 2);
  double area = 0;
  for (auto t : s.triangles) area += 0.5 * face_normal_weighted(s, t).norm();
  EXPECT_NEAR(area, 1.5 * 1.0, 1e-5);
  EXPECT_EQ(s.face_count(), g.face_count() * 16);
}

TEST(Subdivide, NegativeLevelsRejected) { EXPECT_THROW(subdivide_midpoint(test::tetrahedron(), -1), InvalidInput); }

}  // namespace
}  // namespace scanpaint

namespace scanpaint {
namespace {

// Each child corner's UV is the parent face's UVs interpolated at the child corner's barycentric
// coordinates (corners, then edge midpoints), as its position is; seams get a UV per side.
TEST(SubdivideTextured, UvsFollowEachFaceAndSeamsKeepBothSides) {
  const Mesh cube = test::textured_cube();
  const Mesh out = subdivide_midpoint(cube, 1);
  ASSERT_NO_THROW(out.validate());
  ASSERT_EQ(out.vertex_count(), 8u + 18u);
  ASSERT_EQ(out.uv_triangles.size(), 4 * cube.face_count());
  // Six separate squares of the atlas share no UV: each brings its 4 edges and its diagonal.
  EXPECT_EQ(out.uvs.size(), cube.uvs.size() + 6 * 5);
  const Vec3f bary[6] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5f, 0.5f, 0}, {0, 0.5f, 0.5f}, {0.5f, 0, 0.5f}};
  // Child corners as (corner index into bary): a=0 b=1 c=2 ab=3 bc=4 ca=5.
  const int children[4][3] = {{0, 3, 5}, {3, 1, 4}, {5, 4, 2}, {3, 4, 5}};
  for (std::size_t f = 0; f < cube.face_count(); ++f) {
    for (int child = 0; child < 4; ++child) {
      const std::size_t g = 4 * f + static_cast<std::size_t>(child);
      EXPECT_EQ(out.face_texture(g), cube.face_texture(f));
      for (std::size_t k = 0; k < 3; ++k) {
        const Vec3f& w = bary[children[child][k]];
        Vec2f uv = Vec2f::Zero();
        Vec3f p = Vec3f::Zero();
        for (std::size_t j = 0; j < 3; ++j) {
          uv += w[static_cast<int>(j)] * test::corner_uv(cube, f, j);
          p += w[static_cast<int>(j)] * cube.positions[cube.triangles[f][j]];
        }
        EXPECT_LT((test::corner_uv(out, g, k) - uv).norm(), 1e-6f) << "face " << f << " child " << child;
        EXPECT_LT((out.positions[out.triangles[g][k]] - p).norm(), 1e-6f);
      }
    }
  }
  // The vertex on edge (0, 1) is shared by two faces of different squares: one vertex, two UVs.
  const Mesh twice = subdivide_midpoint(cube, 2);
  ASSERT_NO_THROW(twice.validate());
  EXPECT_EQ(twice.textures.size(), 2u);
}

}  // namespace
}  // namespace scanpaint
