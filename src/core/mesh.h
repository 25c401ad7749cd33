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
#include <string>
#include <vector>

#include "core/units.h"

namespace scanpaint {

using Vec2f = Eigen::Vector2f;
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

//! An RGBA8 image that texture coordinates map: row-major, row 0 at the top as image files store it.
//! Texture coordinates follow OBJ and OpenGL: (0, 0) is the bottom-left corner of the image, (1, 1) the
//! top-right, so (u, v) lands on column u * width and row (1 - v) * height (readers of formats with v down,
//! such as glTF, flip v on reading and writing).
struct Texture {
  //! The file name the mesh file gave the image (an MTL map_Kd path, a glTF image name or URI, a PLY
  //! TextureFile comment), kept for writing back; may be empty.
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<Rgba8> texels;
  std::size_t texel_count() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
  friend bool operator==(const Texture&, const Texture&) = default;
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
  //! The file's coordinates are positions + global_shift. Zero except for files far from the origin
  //! (survey coordinates in double precision), which are moved to a local origin on reading so that floats
  //! keep their precision (CloudCompare's "global shift"); writers add it back.
  Vec3d global_shift = Vec3d::Zero();
  //! Empty, or the file's own double coordinates (before the shift) of the first vertices. A writer uses
  //! source_positions[i] for vertex i while positions[i] is still its shifted float (file_position), so an
  //! unedited vertex is written back exactly; a moved or new vertex is written as positions[i] + shift.
  std::vector<Vec3d> source_positions;
  //! Texture coordinates, by corner: empty, or uv_triangles parallel to triangles, uv_triangles[f][k] the
  //! index into uvs of corner k of face f (as OBJ's vt indices). A position with several UVs (a seam) keeps
  //! them all, and vertex identity is that of positions alone, so UVs never split or reorder vertices.
  std::vector<Vec2f> uvs;
  std::vector<Triangle> uv_triangles;
  //! Empty, or the images the UVs map (the scan's own colour, or texel paint). face_textures is empty when
  //! every face uses textures[0], otherwise one texture index per face.
  std::vector<Texture> textures;
  std::vector<std::uint16_t> face_textures;

  std::size_t vertex_count() const { return positions.size(); }
  std::size_t face_count() const { return triangles.size(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_colors() const { return !colors.empty(); }
  bool has_materials() const { return !materials.empty(); }
  bool has_uvs() const { return !uv_triangles.empty(); }
  bool has_textures() const { return !textures.empty(); }
  //! The texture index of face f (0 when face_textures is empty).
  std::size_t face_texture(std::size_t f) const { return face_textures.empty() ? 0 : face_textures[f]; }

  //! Gives every vertex a colour (fill) if the mesh has none yet; existing colours are kept.
  void ensure_colors(Rgba8 fill = kDefaultColor);
  void ensure_materials(Material fill = kDefaultMaterial);
  //! Throws InvalidInput when array sizes disagree, an index is out of range or a position is not finite.
  void validate() const;
  //! Bytes held by the arrays (capacity, not size).
  std::size_t memory_bytes() const;
};

//! Vertex i in the file's coordinates, in double: the exact source coordinate while the vertex has not
//! moved, otherwise positions[i] + global_shift.
Vec3d file_position(const Mesh& mesh, std::size_t i);

//! The shift to subtract from points (file coordinates) before storing them as floats: zero when they are
//! near enough to the origin (every |coordinate| below 1e5) or when shifting would not gain precision (the
//! points span the origin); otherwise the centre of their bounds rounded to whole units (to a multiple of
//! the largest power of ten not above the bounds' largest extent), so the shift is a short, exact number.
Vec3d choose_global_shift(std::span<const Vec3d> points);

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
