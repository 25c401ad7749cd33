#pragma once
// The small mesh the journal target replays onto and the journal seeds are painted on: a grid with every
// attribute array, so every record kind applies.

#include "core/mesh.h"

namespace scanpaint::fuzz {

inline Mesh journal_fuzz_mesh() {
  Mesh m;
  constexpr int n = 6;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) m.positions.push_back({0.1f * x, 0.1f * y, 0.0f});
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const auto v = static_cast<std::uint32_t>(y * (n + 1) + x);
      m.triangles.push_back({{v, v + 1, v + n + 2}});
      m.triangles.push_back({{v, v + n + 2, v + n + 1}});
    }
  compute_vertex_normals(m);
  m.colors.assign(m.positions.size(), kDefaultColor);
  m.materials.assign(m.positions.size(), kDefaultMaterial);
  return m;
}

}  // namespace scanpaint::fuzz
