#pragma once
// The scanned mesh: flat per-vertex and per-face arrays. Vertex count and order are exactly those of the
// file it came from (unreferenced vertices included); only explicit topology operations (subdivision,
// re-polygonalization) change them, and those append new vertices after the existing ones.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/units.h"

namespace scanpaint {

using Vec3f = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
using Triangle = std::array<std::uint32_t, 3>;

struct Rgba8 {
  std::uint8_t r = 255, g = 255, b = 255, a = 255;
  friend bool operator==(const Rgba8&, const Rgba8&) = default;
};

//! The paper's per-vertex "lighting model coefficients", quantized to a byte each like the colour:
//! specular strength = specular / 255, Blinn-Phong exponent = max(1, shininess).
struct Material {
  std::uint8_t specular = 51;
  std::uint8_t shininess = 32;
  friend bool operator==(const Material&, const Material&) = default;
};

inline constexpr Rgba8 kDefaultColor{255, 255, 255, 255};
inline constexpr Material kDefaultMaterial{};

struct Aabb {
  Vec3f min = Vec3f::Constant(std::numeric_limits<float>::infinity());
  Vec3f max = Vec3f::Constant(-std::numeric_limits<float>::infinity());
  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Vec3f& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  Vec3f extent() const { return empty() ? Vec3f::Zero() : Vec3f(max - min); }
  float diagonal() const { return extent().norm(); }
};

struct Mesh {
  std::vector<Vec3f> positions;
  std::vector<Triangle> triangles;
  //! Empty, or one unit normal per vertex.
  std::vector<Vec3f> normals;
  //! Empty (the file had none), or one colour per vertex.
  std::vector<Rgba8> colors;
  //! Empty (the file had none), or one set of lighting coefficients per vertex.
  std::vector<Material> materials;
  //! The units of the file's coordinates when the file says so; usually unknown.
  LengthUnit units = LengthUnit::unknown;

  std::size_t vertex_count() const { return positions.size(); }
  std::size_t face_count() const { return triangles.size(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_colors() const { return !colors.empty(); }
  bool has_materials() const { return !materials.empty(); }

  //! Gives every vertex a colour (fill) if the mesh has none yet; existing colours are kept.
  void ensure_colors(Rgba8 fill = kDefaultColor);
  void ensure_materials(Material fill = kDefaultMaterial);
  //! Throws InvalidInput when array sizes disagree, an index is out of range or a position is not finite.
  void validate() const;
  //! Bytes held by the arrays (capacity, not size).
  std::size_t memory_bytes() const;
};

Aabb bounds(const Mesh& mesh);
Aabb bounds(std::span<const Vec3f> points);

//! Twice the area-weighted normal of a face (the unnormalized cross product).
inline Vec3f face_normal_weighted(const Mesh& mesh, const Triangle& t) {
  const Vec3f& a = mesh.positions[t[0]];
  return (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
}

//! Area-weighted vertex normals for the whole mesh, replacing mesh.normals. Vertices with no faces, or
//! only degenerate ones, get (0, 0, 0).
void compute_vertex_normals(Mesh& mesh);

class Csr;
//! Recomputes the normals of the given vertices only, from their incident faces (vertex_faces is the
//! vertex→face adjacency of this mesh). mesh.normals must already hold one normal per vertex.
void update_vertex_normals(Mesh& mesh, const Csr& vertex_faces, std::span<const std::uint32_t> vertices);

//! Number of vertices referenced by no face.
std::size_t count_unreferenced_vertices(const Mesh& mesh);

}  // namespace scanpaint
