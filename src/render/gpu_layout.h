#pragma once
// How a textured mesh is laid out in GPU buffers. Texture coordinates are per corner (Mesh::uv_triangles),
// but a GPU vertex has one UV, so a position with several UVs (a seam) needs one GPU vertex per distinct UV.
// The layout keeps the mesh's vertex numbering for the first copies: GPU vertex v < N is mesh vertex v (with
// the UV of its first corner), and the extra copies follow, N + e, ordered by their mesh vertex. So the
// copies of the mesh vertices [first, first + count) are one contiguous GPU range (copies_of), and a partial
// colour upload reaches every copy with two buffer updates per attribute.
//
// Faces are drawn grouped by texture (one draw call per texture): `order` lists the mesh faces in drawing
// order (stably sorted by texture, so the identity for a mesh with one texture), `groups` the runs.
// An untextured mesh (no UVs or no textures) has an empty layout: the mesh's own vertices and triangles
// are drawn.

#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "render/renderer.h"

namespace scanpaint::render {

struct GpuMeshLayout {
  //! Faces [first_face, first_face + face_count) of the drawing order use texture `texture`.
  struct Group {
    std::uint32_t texture = 0;
    std::uint32_t first_face = 0;
    std::uint32_t face_count = 0;
  };

  bool textured = false;
  std::size_t mesh_vertices = 0;
  //! Per mesh vertex v, its extra copies are GPU vertices mesh_vertices + [extra_offset[v], extra_offset[v + 1]).
  //! Empty when no vertex has more than one UV.
  std::vector<std::uint32_t> extra_offset;
  //! The mesh vertex of each extra copy (nondecreasing).
  std::vector<std::uint32_t> extra_vertex;
  //! One UV per GPU vertex (unreferenced mesh vertices get (0, 0)).
  std::vector<Vec2f> uvs;
  //! GPU vertex indices of each face, in drawing order.
  std::vector<Triangle> triangles;
  //! order[i]: the mesh face drawn i-th; position[f]: where mesh face f is drawn (inverse of order).
  std::vector<std::uint32_t> order;
  std::vector<std::uint32_t> position;
  std::vector<Group> groups;

  std::size_t gpu_vertex_count() const { return mesh_vertices + extra_vertex.size(); }
  std::size_t extra_count() const { return extra_vertex.size(); }
  //! The extra copies (GPU vertices) of the mesh vertices in `range`; count 0 when they have none.
  VertexRange copies_of(VertexRange range) const;
  //! Bytes held by the arrays.
  std::size_t memory_bytes() const;
};

//! True when the mesh is drawn textured: it has texture coordinates and at least one texture.
bool drawn_textured(const Mesh& mesh);

//! The layout of `mesh` (validated by the caller); empty (textured = false) for an untextured mesh. UVs are
//! compared bit for bit: two UV indices with the same value share a GPU vertex.
GpuMeshLayout build_gpu_layout(const Mesh& mesh);

}  // namespace scanpaint::render
