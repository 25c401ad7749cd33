#include "core/mesh.h"

#include <cmath>
#include <string>

#include "core/errors.h"
#include "core/topology.h"

namespace scanpaint {

void Mesh::ensure_colors(Rgba8 fill) {
  if (colors.size() != positions.size()) colors.resize(positions.size(), fill);
}

void Mesh::ensure_materials(Material fill) {
  if (materials.size() != positions.size()) materials.resize(positions.size(), fill);
}

void Mesh::validate() const {
  const std::size_t n = positions.size();
  if (!normals.empty() && normals.size() != n)
    throw InvalidInput("mesh has " + std::to_string(normals.size()) + " normals for " + std::to_string(n) +
                       " vertices");
  if (!colors.empty() && colors.size() != n)
    throw InvalidInput("mesh has " + std::to_string(colors.size()) + " colours for " + std::to_string(n) +
                       " vertices");
  if (!materials.empty() && materials.size() != n)
    throw InvalidInput("mesh has " + std::to_string(materials.size()) + " materials for " +
                       std::to_string(n) + " vertices");
  for (std::size_t i = 0; i < n; ++i)
    if (!positions[i].allFinite()) throw InvalidInput("vertex " + std::to_string(i) + " has a non-finite position");
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (std::uint32_t v : triangles[f])
      if (v >= n)
        throw InvalidInput("face " + std::to_string(f) + " uses vertex " + std::to_string(v) + " of " +
                           std::to_string(n));
}

std::size_t Mesh::memory_bytes() const {
  return positions.capacity() * sizeof(Vec3f) + triangles.capacity() * sizeof(Triangle) +
         normals.capacity() * sizeof(Vec3f) + colors.capacity() * sizeof(Rgba8) +
         materials.capacity() * sizeof(Material);
}

Aabb bounds(std::span<const Vec3f> points) {
  Aabb box;
  for (const Vec3f& p : points) box.extend(p);
  return box;
}

Aabb bounds(const Mesh& mesh) { return bounds(std::span<const Vec3f>(mesh.positions)); }

void compute_vertex_normals(Mesh& mesh) {
  std::vector<Vec3f> sum(mesh.positions.size(), Vec3f::Zero());
  for (const Triangle& t : mesh.triangles) {
    const Vec3f n = face_normal_weighted(mesh, t);
    sum[t[0]] += n;
    sum[t[1]] += n;
    sum[t[2]] += n;
  }
  for (Vec3f& n : sum) {
    const float len = n.norm();
    n = len > 0.0f ? Vec3f(n / len) : Vec3f::Zero();
  }
  mesh.normals = std::move(sum);
}

void update_vertex_normals(Mesh& mesh, const Csr& vertex_faces, std::span<const std::uint32_t> vertices) {
  SCANPAINT_CHECK(mesh.normals.size() == mesh.positions.size(), "normals must exist before a partial update");
  for (std::uint32_t v : vertices) {
    Vec3f n = Vec3f::Zero();
    for (std::uint32_t f : vertex_faces.row(v)) n += face_normal_weighted(mesh, mesh.triangles[f]);
    const float len = n.norm();
    mesh.normals[v] = len > 0.0f ? Vec3f(n / len) : Vec3f::Zero();
  }
}

std::size_t count_unreferenced_vertices(const Mesh& mesh) {
  std::vector<bool> used(mesh.positions.size(), false);
  for (const Triangle& t : mesh.triangles)
    for (std::uint32_t v : t)
      if (v < used.size()) used[v] = true;
  std::size_t count = 0;
  for (bool u : used) count += u ? 0 : 1;
  return count;
}

}  // namespace scanpaint
