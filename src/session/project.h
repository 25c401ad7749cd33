#pragma once
// The project file (NAME.scanpaint): everything needed to resume a painting session, in one binary
// container written atomically.
//
//   "SPPROJ\r\n", u32 version (2; version 1 files are read too), u32 chunk count, then chunks:
//     char tag[4], u64 payload bytes, payload, u32 CRC-32 of tag, length and payload
//   META  JSON: {"format": "scanpaint-project", "version": 2, "id": "<16 hex>",
//                "mesh": {"source": path, "source_hash": "<16 hex>", "source_bytes": n, "vertices": n,
//                         "faces": n},
//                "registration": REG.json object or null,
//                "brushes": [BRUSH.json objects, each with "channels": {"color", "specular", "shininess"}],
//                "active_brush": i, "tracker": {see TrackerSettings}, "view": {see ViewSettings}}
//   MESH  the painted mesh in full (session/mesh_codec.h): positions (displaced ones included), triangles
//         (after any topology change), normals, colours, coefficients, units
//   CURV  the curve network traced with the painter's curve tool (session/curve_history.h): u32 curves, then
//         per curve u32 n and n u32 mesh vertices; written only when there are curves
// Unknown chunks are skipped (a later version may add some). The mesh is stored whole rather than as edits
// of the source file, so a project opens even when the source has moved or changed; the source's path and
// content hash say where it came from and whether it still matches.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh.h"
#include "core/units.h"
#include "paint/brush.h"
#include "registration/registration_file.h"
#include "session/curve_history.h"
#include "tracking/one_euro_filter.h"

namespace scanpaint::session {

//! Version 2 added the tracker panel's settings (TrackerSettings::replay_speed and on, source
//! "virtual_fastrak"); a version 1 file reads with their defaults.
inline constexpr std::uint32_t kProjectVersion = 2;
inline constexpr std::uint32_t kOldestProjectVersion = 1;

//! The virtual Fastrak the painter's tracker panel can start (tracking/virtual_fastrak.h).
struct VirtualFastrakSettings {
  //! "scan" (the hand runs over the surface) or "idle" (it hovers).
  std::string hand = "scan";
  std::uint32_t scan_count = 600;
  //! Object size: inches per mesh unit; 0 takes it from the mesh's units.
  double inches_per_mesh_unit = 0;
  double rate_hz = 120;
  double noise_in = 0.03;
  std::uint64_t seed = 1;
};

//! How the painter reaches its tracker (see tracking/), as its tracker panel sets it.
struct TrackerSettings {
  //! "none", "fastrak", "virtual_fastrak", "opentrack", "replay" or "spec" (device: the source spec,
  //! tracking/source_spec.h).
  std::string source = "none";
  //! Serial port (fastrak), "address:port" (opentrack) or POSES.csv (replay).
  std::string device;
  int baud = 115200;
  int stylus_station = 1;
  //! The station of a sensor fixed to the object (paint/live_path.h), none: the stylus as the tracker
  //! reports it. META key "reference_station" (null or a station; added within version 2: a file without
  //! it reads none).
  std::optional<int> reference_station;
  LengthUnit units = LengthUnit::in;
  //! Stylus tip in the sensor frame, tracker units (from calibrate-tip).
  std::optional<Eigen::Vector3d> tip_offset;
  tracking::OneEuroConfig filter;
  // Version 2 (META tracker keys "replay" and "virtual_fastrak").
  //! POSES.csv replay: speed factor and whether it loops.
  double replay_speed = 1.0;
  bool replay_loop = false;
  VirtualFastrakSettings virtual_fastrak;
};

//! The painter's view, as its View menu sets it. META key "view" (added within version 2: a file without it
//! reads with these defaults, and older builds skip it).
struct ViewSettings {
  //! The mesh axis drawn up: "x", "-x", "y", "-y", "z" or "-z" (render/camera.h's up_axis_name).
  std::string up_axis = "y";
};

struct Project {
  //! Random, made when the project is created; journals carry it.
  std::uint64_t id = 0;
  //! The mesh file the project started from, its size and content hash (session/hash.h) at import.
  std::filesystem::path mesh_source;
  std::uint64_t mesh_source_bytes = 0;
  std::uint64_t mesh_source_hash = 0;
  //! The painted mesh.
  Mesh mesh;
  std::optional<registration::RegistrationRecord> registration;
  std::vector<paint::Brush> brushes;
  std::size_t active_brush = 0;
  TrackerSettings tracker;
  ViewSettings view;
  //! The curve tool's network (chunk CURV): chains of mesh vertices, each sharing an edge with the next.
  std::vector<CurveChain> curves;
};

//! A new project from a mesh file: reads it (io/mesh_io.h), records its path, size and hash, and gives it a
//! fresh id. Throws IoError as read_mesh, and ResourceLimit (with an estimate) when painting a mesh of its
//! size would not fit in available memory.
Project new_project(const std::filesystem::path& mesh_path);
//! A new project from a mesh made in memory: `source` is recorded as its origin (size and hash 0, so
//! source_unchanged is false). Throws ResourceLimit as new_project.
Project new_project(Mesh mesh, const std::filesystem::path& source);

//! The file's bytes. Throws InvalidInput for a project that cannot be written: an invalid mesh, a brush
//! brush_to_json refuses, an active_brush out of range, non-finite tracker settings, curves that do not run
//! along the mesh's edges (validate_curves).
std::string encode_project(const Project& project);
//! Parses a project file's bytes; `name` is used in messages. Throws IoError naming the file and byte offset
//! (or the META key) for anything malformed: magic, version, a truncated or absurdly sized chunk, a bad
//! checksum, a missing chunk, a mesh that does not validate or disagrees with META, curves off the mesh's
//! edges (naming the CURV chunk); ResourceLimit when the
//! mesh would not fit in available memory. Nothing is allocated for a size the data cannot hold.
Project decode_project(std::span<const char> bytes, const std::filesystem::path& name);

//! The settings part of META (registration, brushes, active_brush, tracker) as compact JSON, for the
//! journal. Throws InvalidInput as encode_project.
std::string encode_settings(const Project& project);
//! Replaces the project's settings with those in `text` (all or nothing). Throws IoError naming the key.
void decode_settings(std::string_view text, const std::filesystem::path& name, Project& project);

//! Writes atomically (temporary file, fsync, rename): on any failure (disk full, no permission, a vanished
//! directory) the previous file is left as it was, and IoError says why, naming the path.
void save_project(const Project& project, const std::filesystem::path& path);
//! Reads and decodes; throws as decode_project, and IoError when the file cannot be read.
Project load_project(const std::filesystem::path& path);

//! Whether the project's source file still has the content it had at import (false when it is gone).
bool source_unchanged(const Project& project);

}  // namespace scanpaint::session
