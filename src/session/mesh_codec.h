#pragma once
// The binary form of a mesh's arrays, shared by the project container (the whole mesh) and the journal
// (snapshots after a topology change or when an attribute array appears). Internal to session/.
//
//   u64 vertex_count, u64 face_count, u8 arrays (bit 0 positions, 1 triangles, 2 normals, 3 colours,
//   4 materials), u8 units, then each included array in that order: positions 12 B, triangles 12 B,
//   normals 12 B, colours 4 B (RGBA), materials 2 B (specular, shininess) per entry.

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
inline constexpr std::uint8_t all = 0x1F;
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
