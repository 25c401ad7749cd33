#include "atlas/bake.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "atlas/atlas.h"
#include "atlas/texel_raster.h"
#include "core/errors.h"
#include "support/test_meshes.h"

namespace scanpaint::atlas {
namespace {

// An icosphere with random vertex colours and coefficients and a fresh atlas at the given texel size.
Mesh painted_sphere(int levels, double texel_size, Atlas* atlas_out = nullptr) {
  Mesh mesh = scanpaint::test::icosphere(levels);
  scanpaint::test::randomize_colors(mesh, 11);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> byte(0, 255);
  mesh.materials.resize(mesh.vertex_count());
  for (Material& m : mesh.materials) m = {static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng))};
  AtlasOptions options;
  options.texel_size = texel_size;
  const Atlas atlas = compute_atlas(mesh, options);
  apply_atlas(mesh, atlas);
  if (atlas_out) *atlas_out = atlas;
  return mesh;
}

int max_difference(const Rgba8& a, const Rgba8& b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b), std::abs(a.a - b.a)});
}

TEST(Bake, TexelsInterpolateTheirFacesVertexColours) {
  Atlas atlas;
  const Mesh mesh = painted_sphere(2, 0.01, &atlas);
  const Texture texture = bake_vertex_colors(mesh, atlas.width, atlas.height, BakeOptions{0});
  ASSERT_EQ(texture.texels.size(), texture.texel_count());
  // Independent of the rasterizer: for each covered-looking texel, find a face containing its centre by
  // brute force over all UV triangles, compute barycentrics in double and interpolate.
  std::mt19937 rng(3);
  int checked = 0;
  for (int trial = 0; trial < 4000 && checked < 400; ++trial) {
    const int x = std::uniform_int_distribution<int>(0, texture.width - 1)(rng);
    const int row = std::uniform_int_distribution<int>(0, texture.height - 1)(rng);
    const Vec2f c = texel_centre_uv(x, row, texture.width, texture.height);
    for (std::uint32_t f = 0; f < mesh.face_count(); ++f) {
      Eigen::Vector2d p[3];
      for (int k = 0; k < 3; ++k) p[k] = mesh.uvs[mesh.uv_triangles[f][k]].cast<double>();
      const Eigen::Vector2d q = c.cast<double>();
      auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
      const double area = cross(p[1] - p[0], p[2] - p[0]);
      const double w0 = cross(p[2] - p[1], q - p[1]) / area, w1 = cross(p[0] - p[2], q - p[2]) / area;
      const double w2 = 1 - w0 - w1;
      if (w0 < 1e-4 || w1 < 1e-4 || w2 < 1e-4) continue;  // strictly inside only
      double r = 0, g = 0, b = 0;
      const double w[3] = {w0, w1, w2};
      for (int k = 0; k < 3; ++k) {
        const Rgba8& col = mesh.colors[mesh.triangles[f][k]];
        r += w[k] * col.r, g += w[k] * col.g, b += w[k] * col.b;
      }
      const Rgba8& t = texture.texels[static_cast<std::size_t>(row) * texture.width + x];
      EXPECT_LE(std::abs(t.r - r), 0.51 + 0.02);
      EXPECT_LE(std::abs(t.g - g), 0.51 + 0.02);
      EXPECT_LE(std::abs(t.b - b), 0.51 + 0.02);
      ++checked;
      break;
    }
  }
  EXPECT_GE(checked, 200);
}

TEST(Bake, VertexToTextureToVertexRoundTrip) {
  // About 270 texels per triangle (320 faces, 4 pi square units at 0.012): random colours (the worst case,
  // sharp changes across every edge) come back within 2 levels with the least-squares rule; most exactly.
  Atlas check;
  const Mesh source = painted_sphere(2, 0.012, &check);
  Mesh mesh = source;
  mesh.textures = {bake_vertex_colors(mesh, check.width, check.height)};
  const std::vector<Rgba8> back = vertex_colors_from_texture(mesh);
  ASSERT_EQ(back.size(), source.vertex_count());
  int worst = 0, exact = 0;
  for (std::size_t v = 0; v < back.size(); ++v) {
    const int d = max_difference(back[v], source.colors[v]);
    worst = std::max(worst, d);
    exact += d == 0;
  }
  EXPECT_LE(worst, 2);
  EXPECT_GE(exact, static_cast<int>(back.size() * 0.7));
  // And again: texture -> vertex -> texture gives the same texture within the same tolerance.
  Mesh again = mesh;
  again.colors = back;
  const Texture rebaked = bake_vertex_colors(again, check.width, check.height);
  int texel_worst = 0;
  for (std::size_t i = 0; i < rebaked.texels.size(); ++i)
    texel_worst = std::max(texel_worst, max_difference(rebaked.texels[i], mesh.textures[0].texels[i]));
  EXPECT_LE(texel_worst, 2);
}

TEST(Bake, MaterialsRoundTrip) {
  Atlas atlas;
  const Mesh mesh = painted_sphere(2, 0.012, &atlas);
  const Texture materials = bake_vertex_materials(mesh, atlas.width, atlas.height);
  const std::vector<Material> back = vertex_materials_from_texture(mesh, materials);
  int worst = 0;
  for (std::size_t v = 0; v < back.size(); ++v)
    worst = std::max({worst, std::abs(back[v].specular - mesh.materials[v].specular),
                      std::abs(back[v].shininess - mesh.materials[v].shininess)});
  EXPECT_LE(worst, 2);
}

TEST(Bake, OneRingAverageSmoothsButKeepsAConstant) {
  Atlas atlas;
  Mesh mesh = painted_sphere(2, 0.012, &atlas);
  mesh.textures = {bake_vertex_colors(mesh, atlas.width, atlas.height)};
  // On random colours the average is pulled toward the neighbours: much worse than least squares.
  const std::vector<Rgba8> average = vertex_colors_from_texture(mesh, TextureToVertexRule::one_ring_average);
  int worst = 0;
  for (std::size_t v = 0; v < average.size(); ++v) worst = std::max(worst, max_difference(average[v], mesh.colors[v]));
  EXPECT_GT(worst, 10);
  // A constant colour comes back exactly under both rules.
  for (Rgba8& c : mesh.colors) c = {10, 200, 30, 255};
  mesh.textures = {bake_vertex_colors(mesh, atlas.width, atlas.height)};
  for (const auto rule : {TextureToVertexRule::least_squares, TextureToVertexRule::one_ring_average})
    for (const Rgba8& c : vertex_colors_from_texture(mesh, rule)) EXPECT_EQ(c, (Rgba8{10, 200, 30, 255}));
}

TEST(Bake, CoarseTextureFallsBackToSamplesAndDilationFillsTheGutter) {
  Atlas atlas;
  Mesh mesh = painted_sphere(2, 0.012, &atlas);
  for (Rgba8& c : mesh.colors) c = {50, 60, 70, 255};
  // A tiny texture: most faces cover no texel centre; every vertex still gets the colour.
  mesh.textures = {bake_vertex_colors(mesh, 8, 8, BakeOptions{8})};
  for (const Rgba8& t : mesh.textures[0].texels) EXPECT_EQ(t, (Rgba8{50, 60, 70, 255}));  // dilated everywhere
  for (const Rgba8& c : vertex_colors_from_texture(mesh)) EXPECT_EQ(c, (Rgba8{50, 60, 70, 255}));
  // Without dilation the texels outside the charts stay transparent black.
  const Texture plain = bake_vertex_colors(mesh, atlas.width, atlas.height, BakeOptions{0});
  std::size_t background = 0;
  for (const Rgba8& t : plain.texels) background += t == Rgba8{0, 0, 0, 0};
  EXPECT_GT(background, 0u);
  const Texture dilated = bake_vertex_colors(mesh, atlas.width, atlas.height, BakeOptions{2});
  std::size_t background_after = 0;
  for (const Rgba8& t : dilated.texels) background_after += t == Rgba8{0, 0, 0, 0};
  EXPECT_LT(background_after, background);
}

TEST(Bake, RefusesMeshesWithoutUvsOrTextures) {
  Mesh mesh = scanpaint::test::icosphere(1);
  EXPECT_THROW(bake_vertex_colors(mesh, 16, 16), InvalidInput);
  EXPECT_THROW(vertex_colors_from_texture(mesh), InvalidInput);
  AtlasOptions options;
  options.texel_size = 0.05;
  apply_atlas(mesh, compute_atlas(mesh, options));
  EXPECT_THROW(vertex_colors_from_texture(mesh), InvalidInput);  // UVs but no texture
  EXPECT_THROW(bake_vertex_colors(mesh, 0, 16), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::atlas
