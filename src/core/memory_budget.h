#pragma once
// Refusing work that would not fit in memory, before allocating, with an estimate, instead of letting the
// kernel's OOM killer end the process (and an unsaved painting with it). The mesh readers check the arrays
// a file's header announces; sessions and the painter check what painting the mesh will hold.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace scanpaint {

//! Bytes one painted vertex and one face cost while painting: the mesh arrays (position, normal, colour,
//! coefficients; the triangle), the canvas's topology, voxel hash, Embree BVH and scratch arrays, and one
//! copy for the undo history and a save. Measured on the bunny (see docs/benchmarks.md, "Session"), rounded
//! up.
inline constexpr std::size_t kPaintBytesPerVertex = 160;
inline constexpr std::size_t kPaintBytesPerFace = 128;

//! MemAvailable from /proc/meminfo, in bytes; nullopt when it cannot be read (then nothing is refused).
std::optional<std::uint64_t> available_memory_bytes();

//! kPaintBytesPerVertex * vertices + kPaintBytesPerFace * faces, saturating.
std::uint64_t estimate_paint_bytes(std::uint64_t vertices, std::uint64_t faces);

//! Throws ResourceLimit, with the estimate and what is available, when a mesh of this size would not fit in
//! available memory (available_memory_bytes(), or `available_bytes` when given). `what` names the mesh.
void check_mesh_fits(std::uint64_t vertices, std::uint64_t faces, const std::string& what,
                     std::optional<std::uint64_t> available_bytes = std::nullopt);

//! Throws ResourceLimit "<what>: <purpose> needs about X, but only Y of memory is available" when `bytes`
//! exceeds the available memory (as check_mesh_fits).
void check_bytes_fit(std::uint64_t bytes, const std::string& what, const std::string& purpose,
                     std::optional<std::uint64_t> available_bytes = std::nullopt);

//! "1.5 GiB", "320 MiB": for messages.
std::string format_bytes(std::uint64_t bytes);

}  // namespace scanpaint
