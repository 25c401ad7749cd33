#include "texel_test_meshes.h"

#include <cmath>
#include <random>

namespace scanpaint::texel::test {

Mesh uv_grid(int n, int k, int size, float bump) {
  Mesh m;
  const float fsize = static_cast<float>(size);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const float x = static_cast<float>(i) / n, y = static_cast<float>(j) / n;
      m.positions.emplace_back(x, y, bump * std::sin(3.0f * x) * std::cos(2.0f * y));
      // Row 4 + k j from the top is v = 1 - (4.5 + k j) / size: exact in float for a power-of-two size.
      m.uvs.emplace_back((4.5f + static_cast<float>(k * i)) / fsize, 1.0f - (4.5f + static_cast<float>(k * j)) / fsize);
    }
  const auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  m.uv_triangles = m.triangles;
  Texture t;
  t.width = t.height = size;
  t.texels.assign(t.texel_count(), Rgba8{255, 255, 255, 255});
  m.textures.push_back(std::move(t));
  compute_vertex_normals(m);
  return m;
}

Mesh random_uv_triangles(int count, int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f), space(-1.0f, 1.0f);
  Mesh m;
  for (int f = 0; f < count; ++f) {
    const Vec2f centre(unit(rng), unit(rng));
    const float scale = 0.05f + 0.3f * unit(rng);
    for (int k = 0; k < 3; ++k) {
      m.positions.emplace_back(space(rng), space(rng), space(rng));
      m.uvs.push_back(centre + scale * Vec2f(space(rng), space(rng)));
    }
    const auto b = static_cast<std::uint32_t>(3 * f);
    m.triangles.push_back({b, b + 1, b + 2});
  }
  m.uv_triangles = m.triangles;
  Texture t;
  t.width = width;
  t.height = height;
  t.texels.assign(t.texel_count(), Rgba8{255, 255, 255, 255});
  m.textures.push_back(std::move(t));
  compute_vertex_normals(m);
  return m;
}

Mesh seam_strip(int n) {
  Mesh m;
  const auto pos = [](float x, float y) {
    if (x <= 1.0f) return Vec3f(x, y, 0.0f);
    return Vec3f(1.0f, y, x - 1.0f);  // folded up by 90 degrees at x = 1
  };
  // Positions: (2n + 1) columns × (n + 1) rows; UVs: chart A columns 0..n, chart B columns n..2n again.
  const int cols = 2 * n + 1;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i < cols; ++i) m.positions.push_back(pos(static_cast<float>(i) / n, static_cast<float>(j) / n));
  const float w = 64.0f, h = 32.0f, span = 12.0f;
  for (int chart = 0; chart < 2; ++chart)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const float column = (chart == 0 ? 4.5f : 40.5f) + span * static_cast<float>(i) / n;
        const float row = 4.5f + span * static_cast<float>(j) / n;
        m.uvs.emplace_back(column / w, 1.0f - row / h);
      }
  const auto vid = [&](int i, int j) { return static_cast<std::uint32_t>(j * cols + i); };
  const auto uid = [&](int chart, int i, int j) { return static_cast<std::uint32_t>(chart * (n + 1) * (n + 1) + j * (n + 1) + i); };
  for (int chart = 0; chart < 2; ++chart)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int gi = chart * n + i;
        m.triangles.push_back({vid(gi, j), vid(gi + 1, j), vid(gi + 1, j + 1)});
        m.triangles.push_back({vid(gi, j), vid(gi + 1, j + 1), vid(gi, j + 1)});
        m.uv_triangles.push_back({uid(chart, i, j), uid(chart, i + 1, j), uid(chart, i + 1, j + 1)});
        m.uv_triangles.push_back({uid(chart, i, j), uid(chart, i + 1, j + 1), uid(chart, i, j + 1)});
      }
  Texture t;
  t.width = static_cast<int>(w);
  t.height = static_cast<int>(h);
  t.texels.assign(t.texel_count(), Rgba8{255, 255, 255, 255});
  m.textures.push_back(std::move(t));
  compute_vertex_normals(m);
  return m;
}

}  // namespace scanpaint::texel::test
