#pragma once
// Textured meshes built in code for the tests of the textured formats, subdivision, the session codec and
// the renderer: UV seams (vertices with several texture coordinates), several textures, exact values.

#include <cstdint>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::test {

//! A texture whose every texel differs from its neighbours (so a flipped or shifted image is caught).
inline Texture patterned_texture(int width, int height, std::uint8_t seed, std::string name = {}) {
  Texture t;
  t.name = std::move(name);
  t.width = width;
  t.height = height;
  t.texels.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      t.texels[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)] = {
          static_cast<std::uint8_t>(x * 37 + seed), static_cast<std::uint8_t>(y * 53 + 2 * seed),
          static_cast<std::uint8_t>((x ^ y) * 29 + 3 * seed), static_cast<std::uint8_t>(255 - ((x + y + seed) % 7))};
  return t;
}

//! The unit cube [0,1]^3 with 8 vertices and 12 triangles (outward), each of its six faces a separate
//! square of a 3x2 atlas, so every vertex lies on a seam (three texture coordinates each). Faces 0-5 (the
//! -z, +z, -y sides) use texture 0 and the rest texture 1 when `two_textures`; UVs are exact binary
//! fractions plus a few awkward floats (0.1f), so bit-exact comparisons mean something.
inline Mesh textured_cube(bool two_textures = true) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  // Quads (outward), two triangles each.
  const std::uint32_t quads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  for (int q = 0; q < 6; ++q) {
    const float u0 = static_cast<float>(q % 3) / 3.0f, v0 = static_cast<float>(q / 3) / 2.0f;
    const float du = 1.0f / 3.0f - 0.1f / 8.0f, dv = 0.5f - 0.1f / 8.0f;
    const auto base = static_cast<std::uint32_t>(m.uvs.size());
    m.uvs.insert(m.uvs.end(), {Vec2f(u0, v0), Vec2f(u0 + du, v0), Vec2f(u0 + du, v0 + dv), Vec2f(u0, v0 + dv)});
    const std::uint32_t* v = quads[q];
    m.triangles.push_back({v[0], v[1], v[2]});
    m.uv_triangles.push_back({base, base + 1, base + 2});
    m.triangles.push_back({v[0], v[2], v[3]});
    m.uv_triangles.push_back({base, base + 2, base + 3});
  }
  m.textures.push_back(patterned_texture(8, 6, 1, "cube_a.png"));
  if (two_textures) {
    m.textures.push_back(patterned_texture(5, 7, 90, "cube_b.png"));
    m.face_textures = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1};
  }
  return m;
}

//! The UV of corner k of face f.
inline Vec2f corner_uv(const Mesh& m, std::size_t f, std::size_t k) { return m.uvs[m.uv_triangles[f][k]]; }

}  // namespace scanpaint::test
