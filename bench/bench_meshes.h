#pragma once
// Meshes the benchmarks share: the glmark2 bunny (package glmark2-data) subdivided 1 -> 4 `levels` times
// (0: 69,666 triangles; 2: 1.1M; 4: 17.8M), built once per process and level.

#include <map>

#include "core/mesh.h"
#include "core/subdivide.h"
#include "io/mesh_io.h"

namespace scanpaint::bench {

inline const Mesh& subdivided_bunny(int levels) {
  static std::map<int, Mesh> cache;
  auto it = cache.find(levels);
  if (it == cache.end()) {
    Mesh base = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
    it = cache.emplace(levels, subdivide_midpoint(base, levels)).first;
  }
  return it->second;
}

}  // namespace scanpaint::bench
