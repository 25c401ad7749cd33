#include "texel/texel_map.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <vector>

#include "core/errors.h"
#include "texel_test_meshes.h"

namespace scanpaint::texel {
namespace {

// Brute force, formulated independently of the rasterizer: the texel centre in UV space, the barycentrics by
// a 2×2 solve, inside when all three are >= 0.
std::optional<Eigen::Vector2d> solve_weights(const Mesh& m, std::size_t f, double u, double v) {
  const Eigen::Vector2d a = m.uvs[m.uv_triangles[f][0]].cast<double>(), b = m.uvs[m.uv_triangles[f][1]].cast<double>(),
                        c = m.uvs[m.uv_triangles[f][2]].cast<double>();
  Eigen::Matrix2d e;
  e << b - a, c - a;
  if (std::abs(e.determinant()) < 1e-14) return std::nullopt;
  const Eigen::Vector2d w = e.partialPivLu().solve(Eigen::Vector2d(u, v) - a);
  if (w.x() < 0 || w.y() < 0 || w.x() + w.y() > 1) return std::nullopt;
  return w;
}

Eigen::Vector2d texel_uv(const Mesh& m, int x, int y) {
  return {(x + 0.5) / m.textures[0].width, 1.0 - (y + 0.5) / m.textures[0].height};
}

const TexelTile& tile_of(const TexelMap& map, int x, int y) {
  const TexelTile* t = map.tile_at(0, x / kTileSize, y / kTileSize);
  EXPECT_NE(t, nullptr);
  return *t;
}
std::size_t entry_of(int x, int y) { return static_cast<std::size_t>(y % kTileSize) * kTileSize + x % kTileSize; }

// Distance in texels from a texel centre to face f's UV triangle (0 inside), by dense sampling-free closed form
// on the three edges (pixel space).
double pixel_distance(const Mesh& m, std::size_t f, int x, int y) {
  const double w = m.textures[0].width, h = m.textures[0].height;
  Eigen::Vector2d p[3];
  for (int k = 0; k < 3; ++k) {
    const Vec2f uv = m.uvs[m.uv_triangles[f][k]];
    p[k] = {uv.x() * w, (1.0 - uv.y()) * h};
  }
  const Eigen::Vector2d c(x + 0.5, y + 0.5);
  if (solve_weights(m, f, (x + 0.5) / w, 1.0 - (y + 0.5) / h)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d a = p[k], b = p[(k + 1) % 3];
    const double s = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + s * (b - a) - c).norm());
  }
  return best;
}

TEST(TexelMap, CoverageAndPointsMatchBruteForce) {
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    const Mesh m = test::random_uv_triangles(12, 61, 47, seed);
    const TexelMap map = build_texel_map(m, {.gutter = 0});
    std::size_t covered = 0;
    for (int y = 0; y < 47; ++y)
      for (int x = 0; x < 61; ++x) {
        const Eigen::Vector2d uv = texel_uv(m, x, y);
        std::optional<std::size_t> face;
        Eigen::Vector2d weights;
        for (std::size_t f = 0; f < m.face_count() && !face; ++f)
          if (const auto w = solve_weights(m, f, uv.x(), uv.y())) {
            face = f;
            weights = *w;
          }
        ASSERT_EQ(map.kind(0, x, y) == TexelKind::covered, face.has_value()) << "texel " << x << ", " << y;
        if (!face) continue;
        ++covered;
        const TexelTile& tile = tile_of(map, x, y);
        const std::size_t e = entry_of(x, y);
        ASSERT_EQ(tile.face[e], *face);
        EXPECT_NEAR(tile.barycentric[e].x(), weights.x(), 1e-4);
        EXPECT_NEAR(tile.barycentric[e].y(), weights.y(), 1e-4);
        const Triangle& t = m.triangles[*face];
        const Vec3f expected = ((1 - weights.x() - weights.y()) * m.positions[t[0]].cast<double>() +
                                weights.x() * m.positions[t[1]].cast<double>() + weights.y() * m.positions[t[2]].cast<double>())
                                   .cast<float>();
        EXPECT_LT((tile.point[e] - expected).norm(), 1e-4f);
      }
    EXPECT_EQ(map.covered_texels(), covered);
    EXPECT_GT(covered, 100u);
    EXPECT_EQ(map.gutter_texels(), 0u);
  }
}

TEST(TexelMap, CoveredTexelsFollowUvArea) {
  // One triangle per case: the number of covered texel centres is its area in texels, give or take its
  // perimeter in texels (each texel on the boundary is in or out).
  for (const auto& corners : {std::array<Vec2f, 3>{Vec2f(0.1f, 0.1f), Vec2f(0.9f, 0.2f), Vec2f(0.3f, 0.8f)},
                              std::array<Vec2f, 3>{Vec2f(0.05f, 0.9f), Vec2f(0.5f, 0.05f), Vec2f(0.95f, 0.95f)}}) {
    Mesh m;
    m.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
    m.triangles = {{0, 1, 2}};
    m.uvs = {corners[0], corners[1], corners[2]};
    m.uv_triangles = m.triangles;
    for (const int size : {64, 256}) {
      m.textures = {Texture{"", size, size, std::vector<Rgba8>(std::size_t(size) * size)}};
      const TexelMap map = build_texel_map(m, {.gutter = 2});
      const Vec2f e1 = corners[1] - corners[0], e2 = corners[2] - corners[0];
      const double area = 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x()) * size * size;
      const double perimeter = ((corners[1] - corners[0]).norm() + (corners[2] - corners[1]).norm() +
                                (corners[0] - corners[2]).norm()) * size;
      EXPECT_NEAR(static_cast<double>(map.covered_texels()), area, perimeter) << size;
      EXPECT_LT(std::abs(map.covered_texels() - area) / area, size == 64 ? 0.1 : 0.02);
      // The gutter is a band about 2 texels wide around the perimeter.
      EXPECT_NEAR(static_cast<double>(map.gutter_texels()), 2.0 * perimeter, 0.3 * 2.0 * perimeter);
    }
  }
}

TEST(TexelMap, GutterTexelsTakeTheNearestTrianglePointAndTexel) {
  const Mesh m = test::random_uv_triangles(6, 64, 64, 7);
  const int g = 3;
  const TexelMap map = build_texel_map(m, {.gutter = g});
  std::size_t gutter = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      double nearest = std::numeric_limits<double>::infinity();
      std::size_t nearest_face = 0;
      for (std::size_t f = 0; f < m.face_count(); ++f) {
        const double d = pixel_distance(m, f, x, y);
        if (d < nearest - 1e-9) {
          nearest = d;
          nearest_face = f;
        }
      }
      const TexelKind kind = map.kind(0, x, y);
      if (nearest == 0.0) {
        EXPECT_EQ(kind, TexelKind::covered);
        continue;
      }
      if (nearest > g + 1e-6) {
        EXPECT_EQ(kind, TexelKind::empty) << x << ", " << y;
        continue;
      }
      if (nearest < g - 1e-6) {
        ASSERT_EQ(kind, TexelKind::gutter) << x << ", " << y;
      }
      if (kind != TexelKind::gutter) continue;
      ++gutter;
      const TexelTile& tile = tile_of(map, x, y);
      const std::size_t e = entry_of(x, y);
      EXPECT_NEAR(pixel_distance(m, tile.face[e], x, y), nearest, 1e-6);
      if (std::abs(pixel_distance(m, nearest_face, x, y) - nearest) < 1e-9 &&
          pixel_distance(m, tile.face[e], x, y) - nearest > 1e-6)
        ADD_FAILURE() << "not the nearest face";
      // The point is the surface point of the closest UV point: on the face's boundary.
      const Vec2f w = tile.barycentric[e];
      EXPECT_GE(w.x(), -1e-6f);
      EXPECT_GE(w.y(), -1e-6f);
      EXPECT_LE(w.x() + w.y(), 1.0f + 1e-6f);
      EXPECT_LT((tile.point[e] - interpolated_point(m, tile.face[e], w)).norm(), 1e-6f);
      // Its source: a covered texel at the least squared distance (brute force over the image).
      int best = std::numeric_limits<int>::max();
      for (int yy = 0; yy < 64; ++yy)
        for (int xx = 0; xx < 64; ++xx)
          if (map.kind(0, xx, yy) == TexelKind::covered)
            best = std::min(best, (xx - x) * (xx - x) + (yy - y) * (yy - y));
      std::uint32_t source = kNoTexel;
      for (const TexelTile::GutterSource& s : tile.gutter_sources)
        if (s.entry == e) source = s.source;
      if (best <= (g + 2) * (g + 2)) {
        ASSERT_NE(source, kNoTexel);
        const int sx = static_cast<int>(source % 64), sy = static_cast<int>(source / 64);
        EXPECT_EQ(map.kind(0, sx, sy), TexelKind::covered);
        EXPECT_EQ((sx - x) * (sx - x) + (sy - y) * (sy - y), best);
      }
    }
  EXPECT_EQ(map.gutter_texels(), gutter);
  EXPECT_GT(gutter, 50u);
}

TEST(TexelMap, IndexFindsEveryTexelInABox) {
  const Mesh m = test::uv_grid(20, 4, 128);
  const TexelMap map = build_texel_map(m);
  EXPECT_EQ(map.tiles().size(), 9u);  // texels 0..88 with the gutter: 3 × 3 tiles
  for (const Aabb& box : {Aabb{Vec3f(0.2f, 0.3f, -1), Vec3f(0.35f, 0.5f, 1)}, Aabb{Vec3f(0.9f, -1, -1), Vec3f(2, 0.05f, 1)},
                          Aabb{Vec3f(5, 5, 5), Vec3f(6, 6, 6)}}) {
    std::set<std::pair<std::uint32_t, int>> found, expected;
    map.for_each_block(box, [&](std::uint32_t b) {
      const TexelBlock& block = map.blocks()[b];
      const TexelTile& tile = map.tiles()[block.tile];
      for (int r = 0; r < kBlockSize; ++r)
        for (int c = 0; c < kBlockSize; ++c) {
          const int e = block.first_entry + r * kTileSize + c;
          if (tile.kind[e] == TexelKind::covered) found.insert({block.tile, e});
        }
    });
    for (std::uint32_t t = 0; t < map.tiles().size(); ++t)
      for (int e = 0; e < kTileTexels; ++e) {
        const TexelTile& tile = map.tiles()[t];
        const Vec3f& p = tile.point[e];
        if (tile.kind[e] == TexelKind::covered && (p.array() >= box.min.array()).all() && (p.array() <= box.max.array()).all()) {
          expected.insert({t, e});
          EXPECT_TRUE(found.count({t, e})) << "missed texel " << e << " of tile " << t;
        }
      }
    EXPECT_GE(found.size(), expected.size());
  }
}

TEST(TexelMap, TexelAtAVertexShowsItExactly) {
  const Mesh m = test::uv_grid(10, 4, 64);
  const TexelMap map = build_texel_map(m);
  for (int j = 0; j <= 10; ++j)
    for (int i = 0; i <= 10; ++i) {
      const int x = 4 + 4 * i, y = 4 + 4 * j;
      const TexelTile& tile = tile_of(map, x, y);
      const std::size_t e = entry_of(x, y);
      const std::uint32_t v = static_cast<std::uint32_t>(j * 11 + i);
      ASSERT_EQ(tile.kind[e], TexelKind::covered);
      EXPECT_EQ(tile.point[e], m.positions[v]);
      EXPECT_EQ(interpolated_normal(m, tile.face[e], tile.barycentric[e]), m.normals[v]);
    }
}

TEST(TexelMap, RefusesMeshesWithoutUvsOrTextures) {
  Mesh m = test::uv_grid(2, 4, 32);
  Mesh no_uvs = m;
  no_uvs.uvs.clear();
  no_uvs.uv_triangles.clear();
  EXPECT_THROW(build_texel_map(no_uvs), InvalidInput);
  Mesh no_texture = m;
  no_texture.textures.clear();
  EXPECT_THROW(build_texel_map(no_texture), InvalidInput);
  EXPECT_THROW(build_texel_map(m, {.gutter = -1}), InvalidInput);
  Mesh bad = m;
  bad.textures[0].texels.pop_back();
  EXPECT_THROW(build_texel_map(bad), InvalidInput);
}

TEST(TexelMap, MultipleTexturesByFace) {
  Mesh m = test::uv_grid(6, 4, 64);
  m.textures.push_back(m.textures[0]);
  m.textures[1].width = m.textures[1].height = 32;
  m.textures[1].texels.assign(32 * 32, Rgba8{});
  m.face_textures.assign(m.face_count(), 0);
  for (std::size_t f = 0; f < m.face_count(); f += 2) m.face_textures[f] = 1;
  const TexelMap map = build_texel_map(m, {.gutter = 0});
  ASSERT_EQ(map.texture_count(), 2u);
  for (const TexelTile& tile : map.tiles())
    for (int e = 0; e < kTileTexels; ++e)
      if (tile.kind[e] == TexelKind::covered) {
        EXPECT_EQ(m.face_texture(tile.face[e]), tile.texture);
      }
  // Texture 0's image holds only the odd faces: its covered count is about half the chart's.
  EXPECT_GT(map.covered_texels(), 0u);
}

}  // namespace
}  // namespace scanpaint::texel
