#include "core/subdivide.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <string>
#include <unordered_map>

#include "core/errors.h"

namespace scanpaint {
namespace {

std::uint8_t mean_byte(std::uint8_t a, std::uint8_t b) {
  return static_cast<std::uint8_t>((static_cast<unsigned>(a) + b + 1u) / 2u);
}

// Texture coordinates follow the faces: the new corner on edge (a, b) of a face gets the mean of that
// face's UVs at a and b, one new UV per distinct UV pair, so faces that share the edge with the same UVs
// share the new one and the two sides of a seam each get their own. New UVs come after the existing ones,
// in face order; the four children of a face keep its texture.
void subdivide_texture_coordinates(const Mesh& mesh, Mesh& out) {
  out.textures = mesh.textures;
  if (!mesh.face_textures.empty()) {
    out.face_textures.resize(4 * mesh.face_textures.size());
    for (std::size_t f = 0; f < mesh.face_textures.size(); ++f)
      std::fill_n(out.face_textures.begin() + static_cast<std::ptrdiff_t>(4 * f), 4, mesh.face_textures[f]);
  }
  if (!mesh.has_uvs()) return;
  out.uvs = mesh.uvs;
  out.uv_triangles.resize(4 * mesh.uv_triangles.size());
  std::unordered_map<std::uint64_t, std::uint32_t> midpoint;
  midpoint.reserve(mesh.uv_triangles.size() * 2);
  const auto mid = [&](std::uint32_t a, std::uint32_t b) -> std::uint32_t {
    if (a == b) return a;
    const std::uint64_t key = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
    const auto [it, inserted] = midpoint.try_emplace(key, static_cast<std::uint32_t>(out.uvs.size()));
    if (inserted) {
      if (out.uvs.size() == std::numeric_limits<std::uint32_t>::max())
        throw ResourceLimit("subdivision would give more than 2^32 - 1 texture coordinates");
      out.uvs.push_back(0.5f * (mesh.uvs[a] + mesh.uvs[b]));
    }
    return it->second;
  };
  for (std::size_t f = 0; f < mesh.uv_triangles.size(); ++f) {
    const auto [a, b, c] = mesh.uv_triangles[f];
    const std::uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    out.uv_triangles[4 * f + 0] = {a, ab, ca};
    out.uv_triangles[4 * f + 1] = {ab, b, bc};
    out.uv_triangles[4 * f + 2] = {ca, bc, c};
    out.uv_triangles[4 * f + 3] = {ab, bc, ca};
  }
}

}  // namespace

Mesh subdivide_midpoint(const Mesh& mesh, const Topology& topology) {
  const Csr& vv = topology.vertex_vertices;
  const std::size_t n = mesh.positions.size();
  // Each undirected edge (a, b), a < b, is the entry of b in row a; number those entries in order.
  std::vector<std::uint32_t> edge_vertex(vv.indices().size(), 0);
  std::uint64_t next = n;
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t begin = vv.offsets()[a];
    const auto row = vv.row(a);
    for (std::size_t i = 0; i < row.size(); ++i)
      if (row[i] > a) edge_vertex[begin + i] = static_cast<std::uint32_t>(std::min<std::uint64_t>(next++, ~0u));
  }
  const std::uint64_t new_faces = 4ull * mesh.triangles.size();
  if (next > std::numeric_limits<std::uint32_t>::max() || new_faces > std::numeric_limits<std::uint32_t>::max())
    throw ResourceLimit("subdivision would give " + std::to_string(next) + " vertices and " +
                        std::to_string(new_faces) + " faces, beyond 32-bit indices");

  auto midpoint_of = [&](std::uint32_t a, std::uint32_t b) -> std::uint32_t {
    if (a == b) return a;
    if (a > b) std::swap(a, b);
    const auto row = vv.row(a);
    const auto it = std::lower_bound(row.begin(), row.end(), b);
    return edge_vertex[vv.offsets()[a] + static_cast<std::uint32_t>(it - row.begin())];
  };

  Mesh out;
  out.units = mesh.units;
  const auto total = static_cast<std::size_t>(next);
  out.positions.resize(total);
  std::copy(mesh.positions.begin(), mesh.positions.end(), out.positions.begin());
  if (mesh.has_colors()) {
    out.colors.resize(total);
    std::copy(mesh.colors.begin(), mesh.colors.end(), out.colors.begin());
  }
  if (mesh.has_materials()) {
    out.materials.resize(total);
    std::copy(mesh.materials.begin(), mesh.materials.end(), out.materials.begin());
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t a = r.begin(); a != r.end(); ++a) {
      const std::uint32_t begin = vv.offsets()[a];
      const auto row = vv.row(a);
      for (std::size_t i = 0; i < row.size(); ++i) {
        const std::uint32_t b = row[i];
        if (b <= a) continue;
        const std::uint32_t m = edge_vertex[begin + i];
        out.positions[m] = 0.5f * (mesh.positions[a] + mesh.positions[b]);
        if (mesh.has_colors()) {
          const Rgba8 ca = mesh.colors[a], cb = mesh.colors[b];
          out.colors[m] = {mean_byte(ca.r, cb.r), mean_byte(ca.g, cb.g), mean_byte(ca.b, cb.b), mean_byte(ca.a, cb.a)};
        }
        if (mesh.has_materials()) {
          const Material ma = mesh.materials[a], mb = mesh.materials[b];
          out.materials[m] = {mean_byte(ma.specular, mb.specular), mean_byte(ma.shininess, mb.shininess)};
        }
      }
    }
  });

  out.triangles.resize(static_cast<std::size_t>(new_faces));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), 8192),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t f = r.begin(); f != r.end(); ++f) {
                        const auto [a, b, c] = mesh.triangles[f];
                        const std::uint32_t ab = midpoint_of(a, b), bc = midpoint_of(b, c), ca = midpoint_of(c, a);
                        out.triangles[4 * f + 0] = {a, ab, ca};
                        out.triangles[4 * f + 1] = {ab, b, bc};
                        out.triangles[4 * f + 2] = {ca, bc, c};
                        out.triangles[4 * f + 3] = {ab, bc, ca};
                      }
                    });
  subdivide_texture_coordinates(mesh, out);
  if (mesh.has_normals()) compute_vertex_normals(out);
  return out;
}

Mesh subdivide_midpoint(const Mesh& mesh, int levels, const Progress* progress) {
  if (levels < 0) throw InvalidInput("subdivision levels must be >= 0, got " + std::to_string(levels));
  Mesh current = mesh;
  for (int level = 0; level < levels; ++level) {
    report(progress, "subdivide", static_cast<double>(level) / levels);
    const Topology topology = build_topology(current);
    current = subdivide_midpoint(current, topology);
  }
  report(progress, "subdivide", 1.0);
  return current;
}

}  // namespace scanpaint
