#pragma once
// The paint journal: every change the canvas makes to the mesh, appended as it happens, so a crash or a
// power loss costs at most the last moments of painting, and recovery rebuilds exactly what was on screen.
//
// What is journaled: the new values of what each sample, undo, redo or edit changed (the vertices of the
// canvas's ChangeSet: colour, coefficients, and positions with normals when geometry moved), not the pose
// samples that caused them. Replay then writes bytes back and is bit-identical by construction: it needs no
// spatial index, no brush (textured colour sources have no file form), and it does not depend on the paint
// engine giving the same result in a later version or another build. The price is size: about 10 bytes per
// changed vertex instead of about 70 per pose sample (docs/benchmarks.md, "Session").
//
// File layout (little-endian):
//   header, 64 bytes: "SPJRNL\r\n", u32 version (2; 1 is read too), u32 header bytes (64), u64 project id,
//     u64 base mesh hash (session/hash.h), u64 base vertex count, u64 base face count, i64 created (Unix ns),
//     u32 reserved (0), u32 CRC-32 of the 60 bytes before it
//   records: u32 payload bytes, u8 type, payload, u32 CRC-32 of the length, type and payload bytes
//     every payload starts with i64 time (Unix ns)
//     type 1, delta:  u8 arrays (mesh_codec.h bits: colours, materials, positions, normals), u32 n,
//                     u32 vertex[n], then n values of each included array in bit order
//     type 2, arrays: u8 full (1: arrays the record lacks are removed), then mesh_codec.h arrays; written
//                     when the counts change (topology) or an attribute array appears
//     type 3, group end: a stroke, undo, redo or edit is complete; u8 kind (GroupKind; version 2, absent in
//                     version 1), which lets recovery rebuild the undo history
//     type 4, settings: the project's brushes, registration and tracker settings as JSON (project.h),
//                     written when they change, so that a recovered session also resumes with them
//     type 5, resize: u64 vertex count, u64 face count (the new counts), u8 arrays (all the mesh's
//                     attribute arrays), u32 n, u32 vertex[n], n values of each array in bit order, u32 m,
//                     u32 face[m], m triangles (3 x u32): a change of counts (displacement splits, their
//                     undo) that lists every appended vertex and face; the rest of the mesh is kept, and
//                     when counts shrink the tail is cut off. A textured mesh's (arrays has the texture
//                     coordinates bit 5) goes on: u64 uv count (the new Mesh::uvs count), the appended UVs
//                     (8 B each; texture coordinates are only appended or cut off), u8 1 and the m faces'
//                     UV triangles (3 x u32) when the mesh has them else u8 0, u8 1 and the m faces' texture
//                     indices (u16) when the mesh has face_textures else u8 0
//     type 6, curves: the painter's curve network changed (session/curve_history.h); u8 op (CurveOp), then
//                     for a stroke, a redo or a replace u32 k and k chains (u32 n, n u32 vertices): the
//                     curves the stroke added, the redo put back, or the whole network; for an undo u32 k,
//                     the number of curves it took off the end. Records carry what they did, so replay
//                     needs no history from before the save; a build without curves stops reading at the
//                     first one (the journal's changes before it are kept)
// Undo after recovery: replay can rebuild the canvas's undo and redo stacks (ReplayOptions::history). Before
// each record is applied it keeps the values the record is about to replace, first touch in its group only;
// at the group's end those values are the group's undo step, and the group's kind says what the canvas did
// with its stacks (a stroke or edit pushed a step, an undo moved one to the redo stack, a redo moved one
// back). An undo or redo group whose change does not match the step it names, a version-1 group (no kind)
// or an arrays record that rewrote existing values clears the history there: undo then reaches back to
// that point, never further than the last save (the journal starts there).
//
// A record that is cut short (a torn write), fails its checksum or does not fit the mesh ends the journal:
// it and everything after it are dropped and reported, never fatal.
//
// Durability (the fdatasync policy): each record is handed to the kernel with one write() as soon as the
// change is applied, so a crash of the process (even SIGKILL) loses nothing that was on screen. A flusher
// thread calls fdatasync() every sync_interval (50 ms) when something was written, so a power loss costs at
// most sync_interval plus one fdatasync's duration (measured: JournalStats::max_unsynced_ms). Painting never
// waits for the disk.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <thread>

#include "core/mesh.h"
#include "session/curve_history.h"

namespace scanpaint::paint {
struct ChangeSet;
class UndoHistory;
}  // namespace scanpaint::paint

namespace scanpaint::session {

inline constexpr std::uint32_t kJournalVersion = 2;
inline constexpr std::uint32_t kOldestJournalVersion = 1;

//! What a group of records was, in a version-2 group end record.
enum class GroupKind : std::uint8_t { stroke = 1, undo = 2, redo = 3, edit = 4 };
inline constexpr std::size_t kJournalHeaderBytes = 64;

struct JournalOptions {
  //! Longest time a written record waits for fdatasync (what a power loss may cost).
  std::chrono::milliseconds sync_interval{50};
  //! false: never fdatasync (a crash still loses nothing; a power loss may). For tests and benchmarks.
  bool sync = true;
};

struct JournalHeader {
  std::uint32_t version = kJournalVersion;
  std::uint64_t project_id = 0;
  std::uint64_t base_mesh_hash = 0;
  std::uint64_t base_vertex_count = 0;
  std::uint64_t base_face_count = 0;
  std::int64_t created_unix_ns = 0;
};

//! The saved state a journal starts from.
struct JournalBase {
  std::uint64_t project_id = 0;
  std::uint64_t mesh_hash = 0;
  std::uint64_t vertex_count = 0, face_count = 0;
  std::uint8_t arrays = 0;  //!< mesh_codec.h bits of the arrays the saved mesh has
  std::uint64_t uv_count = 0;  //!< its texture coordinates (Mesh::uvs)
  static JournalBase of(std::uint64_t project_id, const Mesh& mesh);
};

struct JournalStats {
  std::uint64_t records = 0;
  std::uint64_t bytes = 0;  //!< file size, header included
  std::uint64_t syncs = 0;
  double max_sync_ms = 0;      //!< longest fdatasync
  double max_unsynced_ms = 0;  //!< longest time from a write to the end of the fdatasync that covered it
};

class JournalWriter {
 public:
  //! Creates the journal at `path` for a session whose saved state is `base`, replacing any journal there
  //! (temporary file, fsync, rename, so an old journal survives a failure). Throws IoError naming the path.
  JournalWriter(const std::filesystem::path& path, const JournalBase& base, const JournalOptions& options = {});
  //! Continues a journal after recovery: cuts it to `good_bytes` (dropping a torn tail) and appends from
  //! there; `current` is the mesh as replayed. Throws IoError.
  static std::unique_ptr<JournalWriter> resume(const std::filesystem::path& path, std::uint64_t good_bytes,
                                               const Mesh& current, const JournalOptions& options = {});
  ~JournalWriter();  // final fdatasync (errors ignored: there is no one left to tell)
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;

  //! Records the current values of what `changes` names in `mesh` (and first an arrays record when the
  //! counts or the set of attribute arrays changed). Throws IoError when the write fails (disk full, I/O
  //! error, an earlier failed fdatasync); the journal then still ends at its last complete record.
  void append(const Mesh& mesh, const paint::ChangeSet& changes);
  //! Writes an arrays record if the mesh's counts or attribute arrays differ from what the journal holds
  //! (after a Canvas gave the mesh colours and normals, or a brush gave it coefficients). Throws as append.
  void sync_arrays(const Mesh& mesh);
  //! Records the whole mesh (a full arrays record): after a failed write, this brings the journal back to
  //! the mesh's state. Throws as append.
  void snapshot(const Mesh& mesh);
  //! Marks the end of a stroke, undo, redo or edit. Throws as append.
  void end_group(GroupKind kind);
  //! Records the project's settings (encode_settings in project.h). Throws as append.
  void append_settings(std::string_view settings_json);
  //! Records a change of the curve network: `curves` are the chains a stroke added, a redo put back or a
  //! replace set (empty for an undo), `removed` the curves an undo took off. Throws as append.
  void append_curves(CurveOp op, std::span<const CurveChain> curves, std::uint32_t removed = 0);
  //! fdatasync now (e.g. before telling the user their work is safe). Throws IoError.
  void sync();

  JournalStats stats() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  JournalWriter(const std::filesystem::path& path, const JournalOptions& options);
  void start_flusher();
  void write_record(std::uint8_t type, const std::string& payload_after_time);
  void write_arrays(const Mesh& mesh, bool full, std::uint8_t arrays);
  void append_resize(const Mesh& mesh, const paint::ChangeSet& changes);
  void throw_if_failed();
  void flusher_loop();

  std::filesystem::path path_;
  JournalOptions options_;
  int fd_ = -1;
  std::uint64_t good_size_ = 0;  // bytes up to the end of the last complete record
  // What the journal's records have brought the mesh to (to notice count and array changes).
  std::uint64_t vertex_count_ = 0, face_count_ = 0, uv_count_ = 0;
  std::uint8_t arrays_ = 0;
  std::uint32_t version_ = kJournalVersion;  // of the file being appended to (resume keeps a version-1 file so)
  std::string record_;                       // reused

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool dirty_ = false;
  std::chrono::steady_clock::time_point oldest_unsynced_{};
  int sync_error_ = 0;  // errno of a failed fdatasync, reported by the next append
  JournalStats stats_;
  std::thread flusher_;
};

struct ReplayOptions {
  //! Refuse a journal whose base hash is not the mesh's (it belongs to another save of the project).
  bool check_base = true;
  //! When set (and empty, with the canvas's budget), replay rebuilds in it the undo history the canvas had
  //! (see "Undo after recovery" above). A group left open at the end counts as a finished stroke.
  paint::UndoHistory* history = nullptr;
  //! When set, replay applies the curve records to it (the project's saved curves, with an empty history):
  //! a stroke pushes an undo step, an undo or redo that matches the step on top of its stack moves it; one
  //! that does not (its step was made before the save) changes the curves alone and clears the history.
  CurveHistory* curves = nullptr;
};

//! What a journal held and how much of it was good.
struct JournalReplay {
  JournalHeader header;
  std::uint64_t records = 0;         //!< good records (all types)
  std::uint64_t change_records = 0;  //!< deltas and arrays records among them
  std::uint64_t groups = 0;          //!< group ends among them
  std::uint64_t settings_records = 0;
  std::uint64_t curve_records = 0;  //!< curve network changes (type 6) among them
  //! The last good settings record's JSON; empty when there was none.
  std::string settings;
  std::uint64_t good_bytes = 0;          //!< header plus good records: where appending may continue
  std::uint64_t dropped_bytes = 0;       //!< after them
  std::int64_t last_change_unix_ns = 0;  //!< time of the last good change record (0: none)
  //! Change records after the last group end (a stroke in progress when the journal stopped).
  bool open_group = false;
  //! With ReplayOptions::history: where the rebuilt history had to be cleared (0: it reaches back to the
  //! start of the journal), and why.
  std::uint64_t history_cleared_at_record = 0;
  std::string history_note;
  //! Why reading stopped before the end of the file ("torn record at byte 1234 ..."); empty if it did not.
  std::string problem;
  bool clean() const { return problem.empty(); }
};

//! Reads and checks the header. Throws IoError naming the file and byte when the bytes are not a journal
//! (magic, version, header checksum).
JournalHeader read_journal_header(std::span<const char> bytes, const std::filesystem::path& name);

//! Checks every record's framing and checksum without applying anything. Throws as read_journal_header.
JournalReplay scan_journal(std::span<const char> bytes, const std::filesystem::path& name);

//! Applies the journal's good records to `mesh`, which must be the journal's base state (checked by hash
//! unless options say otherwise): each record entirely or not at all, stopping at the first bad one (torn,
//! wrong checksum, not fitting the mesh, or an arrays record too big for available memory), which is
//! reported in the result, not thrown. Throws IoError for a bad header or a base mismatch; the mesh is then
//! unchanged.
JournalReplay replay_journal(std::span<const char> bytes, const std::filesystem::path& name, Mesh& mesh,
                             const ReplayOptions& options = {});

}  // namespace scanpaint::session
