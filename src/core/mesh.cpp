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
  if (!uv_triangles.empty()) {
    if (uv_triangles.size() != triangles.size())
      throw InvalidInput("mesh has texture coordinates for " + std::to_string(uv_triangles.size()) + " of " +
                         std::to_string(triangles.size()) + " faces");
    for (std::size_t f = 0; f < uv_triangles.size(); ++f)
      for (std::uint32_t t : uv_triangles[f])
        if (t >= uvs.size())
          throw InvalidInput("face " + std::to_string(f) + " uses texture coordinate " + std::to_string(t) +
                             " of " + std::to_string(uvs.size()));
  } else if (!uvs.empty()) {
    throw InvalidInput("mesh has " + std::to_string(uvs.size()) + " texture coordinates but no face uses them");
  }
  for (std::size_t i = 0; i < uvs.size(); ++i)
    if (!uvs[i].allFinite()) throw InvalidInput("texture coordinate " + std::to_string(i) + " is not finite");
  for (std::size_t i = 0; i < textures.size(); ++i) {
    const Texture& t = textures[i];
    if (t.width <= 0 || t.height <= 0 || t.texels.size() != t.texel_count())
      throw InvalidInput("texture " + std::to_string(i) + " (" + t.name + ") has " + std::to_string(t.texels.size()) +
                         " texels for " + std::to_string(t.width) + " x " + std::to_string(t.height));
  }
  if (!face_textures.empty()) {
    if (face_textures.size() != triangles.size())
      throw InvalidInput("mesh has texture indices for " + std::to_string(face_textures.size()) + " of " +
                         std::to_string(triangles.size()) + " faces");
    for (std::size_t f = 0; f < face_textures.size(); ++f)
      if (face_textures[f] >= textures.size())
        throw InvalidInput("face " + std::to_string(f) + " uses texture " + std::to_string(face_textures[f]) +
                           " of " + std::to_string(textures.size()));
  }
}

std::size_t Mesh::memory_bytes() const {
  return positions.capacity() * sizeof(Vec3f) + triangles.capacity() * sizeof(Triangle) +
         normals.capacity() * sizeof(Vec3f) + colors.capacity() * sizeof(Rgba8) +
         materials.capacity() * sizeof(Material) + source_positions.capacity() * sizeof(Vec3d) +
         uvs.capacity() * sizeof(Vec2f) + uv_triangles.capacity() * sizeof(Triangle) +
         face_textures.capacity() * sizeof(std::uint16_t) + [this] {
           std::size_t bytes = 0;
           for (const Texture& t : textures) bytes += t.texels.capacity() * sizeof(Rgba8);
           return bytes;
         }();
}

Vec3d file_position(const Mesh& mesh, std::size_t i) {
  const Vec3f& p = mesh.positions[i];
  if (i < mesh.source_positions.size()) {
    const Vec3d& source = mesh.source_positions[i];
    if ((source - mesh.global_shift).cast<float>() == p) return source;
  }
  return p.cast<double>() + mesh.global_shift;
}

Vec3d choose_global_shift(std::span<const Vec3d> points) {
  constexpr double kFarFromOrigin = 1e5;
  // A shift must cut the largest magnitude at least 16-fold (4 more bits of float precision) to be worth
  // the change of coordinates.
  constexpr double kMinGain = 16.0;
  if (points.empty()) return Vec3d::Zero();
  Vec3d low = points.front(), high = points.front();
  for (const Vec3d& p : points) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  const double magnitude = low.cwiseAbs().cwiseMax(high.cwiseAbs()).maxCoeff();
  if (!(magnitude >= kFarFromOrigin) || !std::isfinite(magnitude)) return Vec3d::Zero();
  const double extent = (high - low).maxCoeff();
  const double step = std::pow(10.0, std::floor(std::log10(std::max(extent, 1.0))));
  const Vec3d shift = (((low + high) / (2.0 * step)).array().round() * step).matrix();
  const double shifted = (low - shift).cwiseAbs().cwiseMax((high - shift).cwiseAbs()).maxCoeff();
  if (shifted * kMinGain > magnitude) return Vec3d::Zero();
  return shift;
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
