#pragma once
// read_mesh / write_mesh: one entry point for every format, chosen by the file extension.
//
// Every reader parses from memory (so the fuzzers and tests can feed it bytes) and reports bad input as an
// IoError naming the file and the line (text) or byte offset (binary): unknown format, truncated data, an
// index out of range, a non-finite coordinate, header counts that exceed the data or are absurd (refused
// before allocating). Every writer goes through AtomicFile: no partial output, ever.
//
// All formats keep vertex count and order exactly as in the file, unreferenced vertices included, unless
// ReadOptions::weld asks for welding.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "core/mesh.h"
#include "core/progress.h"
#include "io/byte_sink.h"

namespace scanpaint::io {

//! threemf (.3mf) and vrml (.wrl) are written only, for colour printing.
enum class MeshFormat { ply, obj, off, stl, glb, threemf, vrml };

//! By extension (case-insensitive): .ply .obj .off .stl .glb .3mf .wrl. Throws IoError "unknown mesh format".
MeshFormat format_from_extension(const std::filesystem::path& path);
std::string_view to_string(MeshFormat format);

struct ReadOptions {
  const Progress* progress = nullptr;
  //! Refuse, with ResourceLimit and an estimate, a file whose mesh would not fit in available memory
  //! (read_mesh: the file's buffer and the arrays it can hold; PLY and OFF: the arrays their headers
  //! announce), instead of being killed by the kernel halfway.
  bool check_memory = true;
  //! The memory to check against; nullopt: MemAvailable from /proc/meminfo.
  std::optional<std::uint64_t> available_memory_bytes;
  //! Merge vertices at exactly the same position (weld_by_position) after reading: for files that split
  //! every corner, such as Blender's GLB with per-corner colours. Renumbers the vertices.
  bool weld = false;
  //! Where the files a mesh file names are looked for (OBJ's mtllib and map_Kd images, a PLY's
  //! `comment TextureFile`), relative names resolved against it. read_mesh uses the mesh file's folder when
  //! this is unset; read_mesh_from_memory reads no other file when it is unset (the textures are then left
  //! out with a warning, the UVs kept).
  std::optional<std::filesystem::path> external_files;
  //! Receives problems that do not stop reading: a texture or MTL file that is missing or does not decode
  //! (the mesh still loads with its UVs; see formats.h). Unset: each is written to stderr as
  //! "scanpaint: warning: ...".
  std::function<void(const std::string&)> warning;
};

struct WriteOptions {
  //! PLY and OBJ/OFF are text or binary as the format allows; PLY defaults to binary little-endian.
  bool ascii = false;
  //! Write per-vertex normals when the mesh has them.
  bool normals = true;
  //! PLY only: empty, or one label per face, written as the face property `uint <face_label_name>` after
  //! vertex_indices (the patches of a curve network). Readers that do not know it skip it.
  std::span<const std::uint32_t> face_labels{};
  std::string face_label_name = "label";
  const Progress* progress = nullptr;
  //! 3MF: one colour per triangle (the mean of its corners) instead of one per vertex, for printers and
  //! slicers that take only per-triangle colour.
  bool print_triangle_colors = false;
};

//! Whether read_mesh can read the format (3MF and VRML are written only).
bool is_readable(MeshFormat format);

//! Throws IoError naming the file and place for bad input, ResourceLimit when the mesh would not fit in
//! memory (see ReadOptions::check_memory).
Mesh read_mesh(const std::filesystem::path& path, const ReadOptions& options = {});
//! `name` is used in error messages only.
Mesh read_mesh_from_memory(std::span<const char> bytes, MeshFormat format, const std::filesystem::path& name,
                           const ReadOptions& options = {});

//! Merges vertices whose positions are exactly equal (+0 and -0 alike) into the first of them, in order of
//! first occurrence, so the result is the same on every run; faces are renumbered, and each merged vertex
//! keeps the normal, colour and coefficients of its first occurrence. Returns how many vertices were
//! removed. This is the one operation that changes vertex order (only when asked for: ReadOptions::weld).
std::size_t weld_by_position(Mesh& mesh);

//! Writes atomically; on any failure an existing file at path is left as it was.
void write_mesh(const Mesh& mesh, const std::filesystem::path& path, const WriteOptions& options = {});
void write_mesh_to_sink(const Mesh& mesh, MeshFormat format, ByteSink& sink, const WriteOptions& options = {},
                        const std::filesystem::path& name = "<memory>");

}  // namespace scanpaint::io
