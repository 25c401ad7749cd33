#pragma once
// The binary form of a mesh's arrays, shared by the project container (the whole mesh) and the journal
// (snapshots after a topology change or when an attribute array appears). Internal to session/.
//
//   u64 vertex_count, u64 face_count, u8 arrays (bit 0 positions, 1 triangles, 2 normals, 3 colours,
//   4 materials, 5 texture coordinates, 6 textures), u8 units, then each included array in that order:
//   positions 12 B, triangles 12 B, normals 12 B, colours 4 B (RGBA), materials 2 B (specular, shininess)
//   per entry; texture coordinates: u64 uv count, the UVs (8 B each), uv_triangles (12 B per face), u8 1
//   when face_textures follow (2 B per face) else 0; textures: u32 count, then per texture u32 name bytes,
//   the name, u32 width, u32 height, the texels (4 B RGBA each, row 0 at the top).
//   Data written before bits 5 and 6 existed decodes as it did.

#include <cstdint>
#include <optional>

#include "core/mesh.h"
#include "session/binary_io.h"

namespace scanpaint::session {

namespace mesh_arrays {
inline constexpr std::uint8_t positions = 1u << 0;
inline constexpr std::uint8_t triangles = 1u << 1;
inline constexpr std::uint8_t normals = 1u << 2;
inline constexpr std::uint8_t colors = 1u << 3;
inline constexpr std::uint8_t materials = 1u << 4;
//! Mesh::uvs, uv_triangles and face_textures, as one array (present when any is).
inline constexpr std::uint8_t texcoords = 1u << 5;
inline constexpr std::uint8_t textures = 1u << 6;
inline constexpr std::uint8_t all = 0x7F;
}  // namespace mesh_arrays

//! The arrays the mesh has (positions and triangles always).
std::uint8_t present_arrays(const Mesh& mesh);

//! Appends the arrays selected by `arrays` (normals, colours and materials only when the mesh has them).
void encode_mesh_arrays(const Mesh& mesh, std::uint8_t arrays, ByteWriter& out);

struct DecodedArrays {
  std::uint64_t vertex_count = 0, face_count = 0;
  std::uint8_t arrays = 0;
  LengthUnit units = LengthUnit::unknown;
};

//! Reads arrays written by encode_mesh_arrays into `mesh`, replacing only the arrays the data holds.
//! Checks every count against the bytes left, and (when `memory_check`) the counts against available
//! memory, before allocating. Throws IoError (naming the offset) for truncated or inconsistent data, and
//! ResourceLimit for a mesh that will not fit; `mesh` is then unchanged. Indices are not checked here.
DecodedArrays decode_mesh_arrays(ByteReader& in, Mesh& mesh, bool memory_check);

}  // namespace scanpaint::session
