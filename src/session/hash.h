#pragma once
// A fast 64-bit content hash (not cryptographic) to tell whether a mesh file or a mesh state is the one a
// project or journal was made from.

#include <cstddef>
#include <cstdint>

#include "core/mesh.h"

namespace scanpaint::session {

//! Hash of a byte range; the same bytes give the same value on every run and machine.
std::uint64_t hash64(const void* data, std::size_t size, std::uint64_t seed = 0) noexcept;

//! Hash of every array of the mesh (positions, triangles, normals, colours, materials, their presence) and
//! its units.
std::uint64_t mesh_hash(const Mesh& mesh) noexcept;

}  // namespace scanpaint::session
