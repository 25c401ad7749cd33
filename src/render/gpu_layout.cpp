#include "render/gpu_layout.h"

#include <algorithm>
#include <bit>
#include <utility>

namespace scanpaint::render {

namespace {

// A UV's two floats, bit for bit, as one sortable key.
std::uint64_t uv_key(const Vec2f& uv) {
  return (static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(uv.x())) << 32) |
         std::bit_cast<std::uint32_t>(uv.y());
}

Vec2f uv_of_key(std::uint64_t key) {
  return {std::bit_cast<float>(static_cast<std::uint32_t>(key >> 32)),
          std::bit_cast<float>(static_cast<std::uint32_t>(key & 0xffffffffu))};
}

}  // namespace

VertexRange GpuMeshLayout::copies_of(VertexRange range) const {
  if (extra_offset.empty() || range.count == 0) return {0, 0};
  const std::uint32_t begin = extra_offset[range.first], end = extra_offset[range.first + range.count];
  return {static_cast<std::uint32_t>(mesh_vertices) + begin, end - begin};
}

std::size_t GpuMeshLayout::memory_bytes() const {
  return extra_offset.capacity() * sizeof(std::uint32_t) + extra_vertex.capacity() * sizeof(std::uint32_t) +
         uvs.capacity() * sizeof(Vec2f) + triangles.capacity() * sizeof(Triangle) +
         order.capacity() * sizeof(std::uint32_t) + position.capacity() * sizeof(std::uint32_t) +
         groups.capacity() * sizeof(Group);
}

bool drawn_textured(const Mesh& mesh) { return mesh.has_uvs() && mesh.has_textures(); }

GpuMeshLayout build_gpu_layout(const Mesh& mesh) {
  GpuMeshLayout layout;
  if (!drawn_textured(mesh)) return layout;
  layout.textured = true;
  const std::size_t n = mesh.vertex_count(), faces = mesh.face_count();
  layout.mesh_vertices = n;

  // The first corner of each vertex gives its first copy's UV; corners with another UV need extra copies.
  std::vector<std::uint64_t> first(n, 0);
  std::vector<bool> seen(n, false);
  layout.uvs.assign(n, Vec2f::Zero());
  std::vector<std::pair<std::uint32_t, std::uint64_t>> extras;
  for (std::size_t f = 0; f < faces; ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[f][k];
      const Vec2f& uv = mesh.uvs[mesh.uv_triangles[f][k]];
      const std::uint64_t key = uv_key(uv);
      if (!seen[v]) {
        seen[v] = true;
        first[v] = key;
        layout.uvs[v] = uv;
      } else if (key != first[v]) {
        extras.emplace_back(v, key);
      }
    }
  }
  std::sort(extras.begin(), extras.end());
  extras.erase(std::unique(extras.begin(), extras.end()), extras.end());
  if (!extras.empty()) {
    layout.extra_offset.assign(n + 1, 0);
    layout.extra_vertex.reserve(extras.size());
    layout.uvs.reserve(n + extras.size());
    for (const auto& [v, key] : extras) {
      ++layout.extra_offset[v + 1];
      layout.extra_vertex.push_back(v);
      layout.uvs.push_back(uv_of_key(key));
    }
    for (std::size_t v = 0; v < n; ++v) layout.extra_offset[v + 1] += layout.extra_offset[v];
  }

  // Faces in drawing order: stably by texture.
  layout.order.resize(faces);
  const std::size_t textures = mesh.textures.size();
  std::vector<std::uint32_t> start(textures + 1, 0);
  for (std::size_t f = 0; f < faces; ++f) ++start[mesh.face_texture(f) + 1];
  for (std::size_t t = 0; t < textures; ++t) {
    if (start[t + 1] > 0)
      layout.groups.push_back({static_cast<std::uint32_t>(t), start[t], start[t + 1]});
    start[t + 1] += start[t];
  }
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < faces; ++f) layout.order[next[mesh.face_texture(f)]++] = static_cast<std::uint32_t>(f);
  }
  layout.position.resize(faces);
  for (std::size_t i = 0; i < faces; ++i) layout.position[layout.order[i]] = static_cast<std::uint32_t>(i);

  layout.triangles.resize(faces);
  for (std::size_t i = 0; i < faces; ++i) {
    const std::size_t f = layout.order[i];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[f][k];
      const std::uint64_t key = uv_key(mesh.uvs[mesh.uv_triangles[f][k]]);
      std::uint32_t gpu = v;
      if (key != first[v]) {
        const auto begin = extras.begin() + layout.extra_offset[v], end = extras.begin() + layout.extra_offset[v + 1];
        const auto it = std::lower_bound(begin, end, std::pair{v, key});
        gpu = static_cast<std::uint32_t>(n + static_cast<std::size_t>(it - extras.begin()));
      }
      layout.triangles[i][k] = gpu;
    }
  }
  return layout;
}

}  // namespace scanpaint::render
