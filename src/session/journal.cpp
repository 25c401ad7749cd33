#include "session/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include "core/errors.h"
#include "paint/canvas.h"
#include "session/binary_io.h"
#include "session/crc32.h"
#include "session/hash.h"
#include "session/mesh_codec.h"

namespace scanpaint::session {
namespace {

constexpr char kMagic[8] = {'S', 'P', 'J', 'R', 'N', 'L', '\r', '\n'};
constexpr std::uint8_t kDelta = 1, kArrays = 2, kGroupEnd = 3, kSettings = 4, kResize = 5, kCurves = 6;
constexpr std::size_t kFrameBytes = 4 + 1 + 4;  // length, type, CRC
constexpr std::uint8_t kDeltaArrays =
    mesh_arrays::colors | mesh_arrays::materials | mesh_arrays::positions | mesh_arrays::normals;

std::string errno_text(int error) { return std::strerror(error); }

std::int64_t now_unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

void write_all(int fd, const char* p, std::size_t n, const std::filesystem::path& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw IoError(path, "journal write failed: " + errno_text(errno));
    }
    if (w == 0) throw IoError(path, "journal write failed: no progress");
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void fsync_directory(const std::filesystem::path& file) {
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

std::string encode_header(const JournalHeader& h) {
  std::string out;
  ByteWriter w(out);
  w.put_bytes(kMagic, sizeof kMagic);
  w.put<std::uint32_t>(kJournalVersion);
  w.put<std::uint32_t>(kJournalHeaderBytes);
  w.put<std::uint64_t>(h.project_id);
  w.put<std::uint64_t>(h.base_mesh_hash);
  w.put<std::uint64_t>(h.base_vertex_count);
  w.put<std::uint64_t>(h.base_face_count);
  w.put<std::int64_t>(h.created_unix_ns);
  w.put<std::uint32_t>(0);
  w.put<std::uint32_t>(crc32(out.data(), out.size()));
  return out;
}

// One record's framing, checked; `payload` then spans the payload bytes.
struct Frame {
  std::uint8_t type = 0;
  std::span<const char> payload;
};

// nullopt and `problem` set when the bytes at `at` are not a complete, intact record.
std::optional<Frame> next_frame(std::span<const char> bytes, std::size_t at, std::string& problem) {
  const std::size_t left = bytes.size() - at;
  if (left < kFrameBytes) {
    problem = "torn record at byte " + std::to_string(at) + " (" + std::to_string(left) + " bytes of a frame)";
    return std::nullopt;
  }
  std::uint32_t length;
  std::memcpy(&length, bytes.data() + at, 4);
  if (length > left - kFrameBytes) {
    problem = "torn record at byte " + std::to_string(at) + " (its length says " + std::to_string(length) + " bytes, " +
              std::to_string(left - kFrameBytes) + " follow)";
    return std::nullopt;
  }
  std::uint32_t stored;
  std::memcpy(&stored, bytes.data() + at + 5 + length, 4);
  if (crc32(bytes.data() + at, 5 + length) != stored) {
    problem = "record at byte " + std::to_string(at) + " fails its checksum";
    return std::nullopt;
  }
  Frame f;
  f.type = static_cast<std::uint8_t>(bytes[at + 4]);
  f.payload = bytes.subspan(at + 5, length);
  return f;
}

// A delta record decoded and checked against the mesh, ready to apply.
struct Delta {
  std::uint8_t arrays = 0;
  std::vector<std::uint32_t> vertices;
  std::vector<Rgba8> colors;
  std::vector<Material> materials;
  std::vector<Vec3f> positions, normals;
};

Delta decode_delta(ByteReader& in, const Mesh& mesh) {
  Delta d;
  d.arrays = in.get<std::uint8_t>("delta arrays");
  if (d.arrays & ~kDeltaArrays) in.fail("delta holds unknown arrays " + std::to_string(d.arrays));
  if ((d.arrays & mesh_arrays::normals) && !(d.arrays & mesh_arrays::positions))
    in.fail("delta holds normals without positions");
  if ((d.arrays & present_arrays(mesh)) != d.arrays) in.fail("delta holds an array the mesh does not have");
  const auto n = in.get<std::uint32_t>("delta vertex count");
  in.get_array(n, d.vertices, "delta vertices");
  for (std::uint32_t v : d.vertices)
    if (v >= mesh.vertex_count())
      in.fail("delta vertex " + std::to_string(v) + " out of range (" + std::to_string(mesh.vertex_count()) +
              " vertices)");
  if (d.arrays & mesh_arrays::positions) in.get_array(n, d.positions, "delta positions");
  if (d.arrays & mesh_arrays::normals) in.get_array(n, d.normals, "delta normals");
  if (d.arrays & mesh_arrays::colors) in.get_array(n, d.colors, "delta colours");
  if (d.arrays & mesh_arrays::materials) in.get_array(n, d.materials, "delta materials");
  for (const Vec3f& p : d.positions)
    if (!p.allFinite()) in.fail("delta position is not finite");
  if (!in.at_end()) in.fail("delta has " + std::to_string(in.remaining()) + " bytes after its values");
  return d;
}

void apply_delta(const Delta& d, Mesh& mesh) {
  for (std::size_t i = 0; i < d.vertices.size(); ++i) {
    const std::uint32_t v = d.vertices[i];
    if (d.arrays & mesh_arrays::positions) mesh.positions[v] = d.positions[i];
    if (d.arrays & mesh_arrays::normals) mesh.normals[v] = d.normals[i];
    if (d.arrays & mesh_arrays::colors) mesh.colors[v] = d.colors[i];
    if (d.arrays & mesh_arrays::materials) mesh.materials[v] = d.materials[i];
  }
}

// A resize record: the counts change (a displacement split edges, or its undo dropped the new vertices),
// and it carries every vertex and face the change touched, appended ones included, so the rest of the mesh
// is kept as it is. Decoded and checked whole before anything is applied.
struct Resize {
  std::uint64_t vertex_count = 0, face_count = 0;
  Delta vertices;
  std::vector<std::uint32_t> faces;
  std::vector<Triangle> triangles;
  // A textured mesh's: the new texture coordinate count, the appended ones, and the listed faces' UV
  // triangles and texture indices (each when the mesh has them).
  bool texcoords = false, uv_faces = false, per_face_textures = false;
  std::uint64_t uv_count = 0;
  std::vector<Vec2f> uvs;
  std::vector<Triangle> uv_triangles;
  std::vector<std::uint16_t> face_textures;
};

Resize decode_resize(ByteReader& in, const Mesh& mesh) {
  Resize r;
  r.vertex_count = in.get<std::uint64_t>("resize vertex count");
  r.face_count = in.get<std::uint64_t>("resize face count");
  const std::uint64_t old_vertices = mesh.vertex_count(), old_faces = mesh.face_count();
  // Every appended vertex and face is listed, so the counts can grow by at most what the record holds.
  if (r.vertex_count > old_vertices + in.remaining() / 4 || r.face_count > old_faces + in.remaining() / 4 ||
      r.vertex_count >= std::numeric_limits<std::uint32_t>::max())
    in.fail("resize record counts " + std::to_string(r.vertex_count) + " / " + std::to_string(r.face_count) +
            " cannot be reached from " + std::to_string(old_vertices) + " / " + std::to_string(old_faces));
  Delta& d = r.vertices;
  d.arrays = in.get<std::uint8_t>("resize arrays");
  if (d.arrays != (present_arrays(mesh) & (kDeltaArrays | mesh_arrays::texcoords)))
    in.fail("resize record arrays " + std::to_string(d.arrays) + " are not the mesh's");
  const auto n = in.get<std::uint32_t>("resize vertex entries");
  in.get_array(n, d.vertices, "resize vertices");
  if (d.arrays & mesh_arrays::positions) in.get_array(n, d.positions, "resize positions");
  if (d.arrays & mesh_arrays::normals) in.get_array(n, d.normals, "resize normals");
  if (d.arrays & mesh_arrays::colors) in.get_array(n, d.colors, "resize colours");
  if (d.arrays & mesh_arrays::materials) in.get_array(n, d.materials, "resize materials");
  const auto m = in.get<std::uint32_t>("resize face entries");
  in.get_array(m, r.faces, "resize faces");
  in.get_array(m, r.triangles, "resize triangles");
  if (d.arrays & mesh_arrays::texcoords) {
    r.texcoords = true;
    r.uv_count = in.get<std::uint64_t>("resize texture coordinate count");
    const std::uint64_t old_uvs = mesh.uvs.size();
    if (r.uv_count > old_uvs + in.remaining() / sizeof(Vec2f) || r.uv_count >= std::numeric_limits<std::uint32_t>::max())
      in.fail("resize record texture coordinate count " + std::to_string(r.uv_count) + " cannot be reached from " +
              std::to_string(old_uvs));
    if (r.uv_count > old_uvs) in.get_array(r.uv_count - old_uvs, r.uvs, "resize texture coordinates");
    const auto uv_faces = in.get<std::uint8_t>("resize uv triangles flag");
    if (uv_faces > 1 || (uv_faces == 1) != mesh.has_uvs())
      in.fail("resize record texture coordinates by corner do not match the mesh's");
    r.uv_faces = uv_faces == 1;
    if (r.uv_faces) in.get_array(m, r.uv_triangles, "resize uv triangles");
    const auto per_face = in.get<std::uint8_t>("resize face textures flag");
    if (per_face > 1 || (per_face == 1) != !mesh.face_textures.empty())
      in.fail("resize record face textures do not match the mesh's");
    r.per_face_textures = per_face == 1;
    if (r.per_face_textures) in.get_array(m, r.face_textures, "resize face textures");
  }
  if (!in.at_end()) in.fail("resize record has " + std::to_string(in.remaining()) + " bytes after its values");
  for (const Vec2f& uv : r.uvs)
    if (!uv.allFinite()) in.fail("resize texture coordinate is not finite");
  for (std::size_t i = 0; i < r.uv_triangles.size(); ++i)
    for (const std::uint32_t t : r.uv_triangles[i])
      if (t >= r.uv_count)
        in.fail("resize face " + std::to_string(r.faces[i]) + " uses texture coordinate " + std::to_string(t));
  for (std::size_t i = 0; i < r.face_textures.size(); ++i)
    if (r.face_textures[i] >= mesh.textures.size())
      in.fail("resize face " + std::to_string(r.faces[i]) + " uses texture " + std::to_string(r.face_textures[i]));
  if (r.uv_faces && r.uv_count < mesh.uvs.size()) {
    // Faces kept as they are must not use a texture coordinate that goes away.
    std::vector<bool> listed(std::min<std::uint64_t>(r.face_count, mesh.face_count()), false);
    for (const std::uint32_t f : r.faces)
      if (f < listed.size()) listed[f] = true;
    for (std::size_t f = 0; f < listed.size(); ++f)
      if (!listed[f])
        for (const std::uint32_t t : mesh.uv_triangles[f])
          if (t >= r.uv_count) in.fail("resize record drops texture coordinate " + std::to_string(t) + " still used");
  }
  for (const Vec3f& p : d.positions)
    if (!p.allFinite()) in.fail("resize position is not finite");
  // Appended vertices and faces must all be listed; every index must fit the new counts.
  std::vector<bool> seen_vertex(r.vertex_count > old_vertices ? r.vertex_count - old_vertices : 0, false);
  for (const std::uint32_t v : d.vertices) {
    if (v >= r.vertex_count) in.fail("resize vertex " + std::to_string(v) + " out of range");
    if (v >= old_vertices) seen_vertex[v - old_vertices] = true;
  }
  std::vector<bool> seen_face(r.face_count > old_faces ? r.face_count - old_faces : 0, false);
  for (std::size_t i = 0; i < r.faces.size(); ++i) {
    const std::uint32_t f = r.faces[i];
    if (f >= r.face_count) in.fail("resize face " + std::to_string(f) + " out of range");
    if (f >= old_faces) seen_face[f - old_faces] = true;
    for (const std::uint32_t v : r.triangles[i])
      if (v >= r.vertex_count) in.fail("resize face " + std::to_string(f) + " uses vertex " + std::to_string(v));
  }
  if (std::find(seen_vertex.begin(), seen_vertex.end(), false) != seen_vertex.end())
    in.fail("resize record leaves an appended vertex without values");
  if (std::find(seen_face.begin(), seen_face.end(), false) != seen_face.end())
    in.fail("resize record leaves an appended face without indices");
  if (r.vertex_count < old_vertices) {
    // Faces the record keeps as they are must not use a vertex that goes away.
    std::vector<bool> listed(std::min<std::uint64_t>(r.face_count, old_faces), false);
    for (const std::uint32_t f : r.faces)
      if (f < listed.size()) listed[f] = true;
    for (std::size_t f = 0; f < listed.size(); ++f)
      if (!listed[f])
        for (const std::uint32_t v : mesh.triangles[f])
          if (v >= r.vertex_count) in.fail("resize record drops vertex " + std::to_string(v) + " still used");
  }
  return r;
}

void apply_resize(const Resize& r, Mesh& mesh) {
  const auto vertices = static_cast<std::size_t>(r.vertex_count);
  mesh.positions.resize(vertices, Vec3f::Zero());
  if (mesh.has_normals()) mesh.normals.resize(vertices, Vec3f::Zero());
  if (mesh.has_colors()) mesh.colors.resize(vertices, kDefaultColor);
  if (mesh.has_materials()) mesh.materials.resize(vertices, kDefaultMaterial);
  mesh.triangles.resize(static_cast<std::size_t>(r.face_count), Triangle{0, 0, 0});
  apply_delta(r.vertices, mesh);
  for (std::size_t i = 0; i < r.faces.size(); ++i) mesh.triangles[r.faces[i]] = r.triangles[i];
  if (!r.texcoords) return;
  mesh.uvs.resize(std::min<std::size_t>(static_cast<std::size_t>(r.uv_count), mesh.uvs.size()));
  mesh.uvs.insert(mesh.uvs.end(), r.uvs.begin(), r.uvs.end());
  const auto faces = static_cast<std::size_t>(r.face_count);
  if (r.uv_faces) {
    mesh.uv_triangles.resize(faces, Triangle{0, 0, 0});
    for (std::size_t i = 0; i < r.faces.size(); ++i) mesh.uv_triangles[r.faces[i]] = r.uv_triangles[i];
  }
  if (r.per_face_textures) {
    mesh.face_textures.resize(faces, 0);
    for (std::size_t i = 0; i < r.faces.size(); ++i) mesh.face_textures[r.faces[i]] = r.face_textures[i];
  }
}

// Decodes an arrays record into a mesh built beside the current one, swapped in only when whole and valid.
void apply_arrays(ByteReader& in, Mesh& mesh) {
  const auto full = in.get<std::uint8_t>("arrays kind");
  if (full > 1) in.fail("arrays record kind " + std::to_string(full) + " is not 0 or 1");
  Mesh next;
  const DecodedArrays d = decode_mesh_arrays(in, next, true);
  if (!in.at_end()) in.fail("arrays record has " + std::to_string(in.remaining()) + " bytes after its arrays");
  const std::size_t vertices = (d.arrays & mesh_arrays::positions) ? next.positions.size() : mesh.vertex_count();
  if (d.vertex_count != vertices) in.fail("arrays record vertex count disagrees with the mesh");
  if (!(d.arrays & mesh_arrays::triangles) && d.face_count != mesh.face_count())
    in.fail("arrays record face count disagrees with the mesh");
  // Arrays the record leaves out: kept (must still fit) or, for a full record, removed.
  auto take = [&](auto& from, auto& to, std::uint8_t bit) {
    if (!(d.arrays & bit)) {
      if (full)
        to.clear();
      else
        to.swap(from);
    }
  };
  take(mesh.positions, next.positions, mesh_arrays::positions);
  take(mesh.triangles, next.triangles, mesh_arrays::triangles);
  take(mesh.normals, next.normals, mesh_arrays::normals);
  take(mesh.colors, next.colors, mesh_arrays::colors);
  take(mesh.materials, next.materials, mesh_arrays::materials);
  take(mesh.uvs, next.uvs, mesh_arrays::texcoords);
  take(mesh.uv_triangles, next.uv_triangles, mesh_arrays::texcoords);
  take(mesh.face_textures, next.face_textures, mesh_arrays::texcoords);
  take(mesh.textures, next.textures, mesh_arrays::textures);
  std::string why;
  try {
    next.validate();
  } catch (const InvalidInput& e) {
    why = e.what();
  }
  if (!why.empty()) {
    // Give back what was taken, so a refused record leaves the mesh as it was.
    if (!full) {
      take(next.positions, mesh.positions, mesh_arrays::positions);
      take(next.triangles, mesh.triangles, mesh_arrays::triangles);
      take(next.normals, mesh.normals, mesh_arrays::normals);
      take(next.colors, mesh.colors, mesh_arrays::colors);
      take(next.materials, mesh.materials, mesh_arrays::materials);
    }
    in.fail("arrays record gives an invalid mesh: " + why);
  }
  next.units = d.units;
  mesh = std::move(next);
}

// Rebuilds the canvas's undo history while the journal replays ("Undo after recovery" in journal.h). Before a
// record is applied, the values it is about to replace are kept, the first time each vertex array entry or
// face is touched in the group, for the entries that existed when the group began; at the group's end those
// kept values, less the ones that did not change, are the group's step (a MeshDelta whose counts are those
// at the group's start, with the cut-off vertices and faces as its tail when the group shrank the mesh).
class HistoryRebuilder {
 public:
  explicit HistoryRebuilder(paint::UndoHistory& history) : history_(history) {}

  void before_delta(const Delta& d, const Mesh& mesh) {
    begin(mesh);
    const bool geometry = d.arrays & (mesh_arrays::positions | mesh_arrays::normals);
    for (const std::uint32_t v : d.vertices) {
      if (geometry) keep(v, kGeometry, mesh);
      if (d.arrays & mesh_arrays::colors) keep(v, kColor, mesh);
      if (d.arrays & mesh_arrays::materials) keep(v, kMaterial, mesh);
    }
  }

  void before_resize(const Resize& r, const Mesh& mesh) {
    begin(mesh);
    const std::size_t vertices = mesh.vertex_count(), faces = mesh.face_count();
    for (const std::uint32_t v : r.vertices.vertices)
      if (v < vertices) keep_all(v, mesh);
    for (std::size_t v = static_cast<std::size_t>(r.vertex_count); v < vertices; ++v)
      keep_all(static_cast<std::uint32_t>(v), mesh);  // cut off: their values go to the tail
    for (const std::uint32_t f : r.faces)
      if (f < faces) keep_face(f, mesh);
    for (std::size_t f = static_cast<std::size_t>(r.face_count); f < faces; ++f)
      keep_face(static_cast<std::uint32_t>(f), mesh);
    if (r.texcoords && r.uv_count < uv_floor_) {
      // Texture coordinates are appended and cut off, never rewritten: below the lowest count the group has
      // seen they still hold their values from the group's start.
      const auto to = static_cast<std::size_t>(r.uv_count);
      const std::size_t from = std::min(uv_floor_, mesh.uvs.size());
      cut_uvs_.insert(cut_uvs_.begin(), mesh.uvs.begin() + static_cast<std::ptrdiff_t>(to),
                      mesh.uvs.begin() + static_cast<std::ptrdiff_t>(from));
      uv_floor_ = to;
    }
  }

  //! An arrays record is about to replace `before` by `after`: harmless when it only added attribute arrays
  //! (their default values) and kept every count and value; otherwise the history cannot follow it.
  void arrays_replaced(const Mesh& before, const Mesh& after) {
    begin(before);
    const bool same = before.positions == after.positions && before.triangles == after.triangles &&
                      (before.normals.empty() || before.normals == after.normals) &&
                      (before.colors.empty() || before.colors == after.colors) &&
                      (before.materials.empty() || before.materials == after.materials) &&
                      before.uvs == after.uvs && before.uv_triangles == after.uv_triangles &&
                      before.face_textures == after.face_textures && before.textures == after.textures;
    if (!same) barrier_ = "an arrays record rewrote the mesh";
  }

  void end_group(std::optional<GroupKind> kind, const Mesh& mesh, std::uint64_t record, JournalReplay& r) {
    if (!open_) {
      if (!kind) clear(record, "a group end without its kind (a version-1 journal)", r);
      return;
    }
    paint::MeshDelta step = take_step(mesh);
    if (!barrier_.empty()) {
      clear(record, barrier_, r);
    } else if (!kind) {
      clear(record, "a group end without its kind (a version-1 journal)", r);
    } else if (*kind == GroupKind::stroke || *kind == GroupKind::edit) {
      if (!step.is_noop(mesh)) history_.push(std::move(step));
    } else if (*kind == GroupKind::undo) {
      if (history_.newest_undo() && explains(*history_.newest_undo(), step, mesh))
        history_.record_undone(std::move(step));
      else
        clear(record, "an undo the history does not explain", r);
    } else {
      if (history_.newest_redo() && explains(*history_.newest_redo(), step, mesh))
        history_.record_redone(std::move(step));
      else
        clear(record, "a redo the history does not explain", r);
    }
    reset();
  }

  bool open() const { return open_; }

 private:
  static constexpr std::uint8_t kGeometry = 1, kColor = 2, kMaterial = 4;

  void begin(const Mesh& mesh) {
    if (open_) return;
    open_ = true;
    start_vertices_ = mesh.vertex_count();
    start_faces_ = mesh.face_count();
    start_uvs_ = uv_floor_ = mesh.uvs.size();
    start_uv_faces_ = mesh.has_uvs();
    start_face_textures_ = !mesh.face_textures.empty();
    // All clear: reset() clears only the entries the last group kept, so a group costs what it touched.
    if (kept_.size() < start_vertices_) kept_.resize(start_vertices_, 0);
    if (kept_face_.size() < start_faces_) kept_face_.resize(start_faces_, false);
  }

  void keep(std::uint32_t v, std::uint8_t what, const Mesh& mesh) {
    if (v >= start_vertices_ || (kept_[v] & what)) return;
    if (what == kGeometry) {
      geometry_.push_back(v);
      positions_.push_back(mesh.positions[v]);
      if (mesh.has_normals()) normals_.push_back(mesh.normals[v]);
    } else if (what == kColor) {
      if (!mesh.has_colors()) return;
      color_.push_back(v);
      colors_.push_back(mesh.colors[v]);
    } else {
      if (!mesh.has_materials()) return;
      material_.push_back(v);
      materials_.push_back(mesh.materials[v]);
    }
    kept_[v] |= what;
  }

  void keep_all(std::uint32_t v, const Mesh& mesh) {
    keep(v, kGeometry, mesh);
    keep(v, kColor, mesh);
    keep(v, kMaterial, mesh);
  }

  void keep_face(std::uint32_t f, const Mesh& mesh) {
    if (f >= start_faces_ || kept_face_[f]) return;
    kept_face_[f] = true;
    faces_.push_back(f);
    triangles_.push_back(mesh.triangles[f]);
    uv_triangles_.push_back(mesh.has_uvs() ? mesh.uv_triangles[f] : Triangle{0, 0, 0});
    face_textures_.push_back(mesh.face_textures.empty() ? std::uint16_t{0} : mesh.face_textures[f]);
  }

  // The group's step against `mesh` (the state at its end): sparse entries for the values that changed and
  // still exist, the tail for the vertices and faces the group cut off.
  paint::MeshDelta take_step(const Mesh& mesh) {
    paint::MeshDelta step;
    step.vertex_count = start_vertices_;
    step.face_count = start_faces_;
    step.uv_count = start_uvs_;
    const std::size_t common_vertices = std::min(start_vertices_, mesh.vertex_count());
    const std::size_t common_faces = std::min(start_faces_, mesh.face_count());
    const std::size_t cut_vertices = start_vertices_ - common_vertices, cut_faces = start_faces_ - common_faces;
    if (cut_vertices > 0) {
      step.tail.positions.resize(cut_vertices);
      if (mesh.has_normals()) step.tail.normals.resize(cut_vertices);
      if (mesh.has_colors()) step.tail.colors.resize(cut_vertices);
      if (mesh.has_materials()) step.tail.materials.resize(cut_vertices);
    }
    step.tail.triangles.resize(cut_faces);
    // Texture coordinates: the per-face arrays follow the faces; cut-off UVs go to the tail; UVs cut and
    // appended again within the group must be as they were (a delta holds no rewritten UVs).
    if (start_uv_faces_ != mesh.has_uvs() || start_face_textures_ != !mesh.face_textures.empty())
      barrier_ = "a group added or removed texture coordinates";
    const bool uv_faces = start_uv_faces_ && mesh.has_uvs();
    const bool per_face_textures = start_face_textures_ && !mesh.face_textures.empty();
    if (uv_faces) step.tail.uv_triangles.resize(cut_faces);
    if (per_face_textures) step.tail.face_textures.resize(cut_faces);
    const std::size_t common_uvs = std::min(start_uvs_, mesh.uvs.size());
    if (common_uvs < uv_floor_) {
      barrier_ = "texture coordinates the history cannot follow";
    } else {
      step.tail.uvs.assign(cut_uvs_.begin() + static_cast<std::ptrdiff_t>(common_uvs - uv_floor_), cut_uvs_.end());
      for (std::size_t i = uv_floor_; i < common_uvs; ++i)
        if (std::memcmp(mesh.uvs[i].data(), cut_uvs_[i - uv_floor_].data(), sizeof(Vec2f)) != 0)
          barrier_ = "a group rewrote texture coordinates";
    }
    const bool normals = mesh.has_normals() && normals_.size() == geometry_.size();
    for (std::size_t i = 0; i < geometry_.size(); ++i) {
      const std::uint32_t v = geometry_[i];
      if (v >= common_vertices) {
        step.tail.positions[v - common_vertices] = positions_[i];
        if (normals) step.tail.normals[v - common_vertices] = normals_[i];
      } else if (mesh.positions[v] != positions_[i] || (normals && mesh.normals[v] != normals_[i])) {
        step.geometry_vertices.push_back(v);
        step.positions.push_back(positions_[i]);
        if (normals) step.normals.push_back(normals_[i]);
      }
    }
    for (std::size_t i = 0; i < color_.size(); ++i) {
      const std::uint32_t v = color_[i];
      if (v >= common_vertices) {
        if (mesh.has_colors()) step.tail.colors[v - common_vertices] = colors_[i];
      } else if (mesh.has_colors() && mesh.colors[v] != colors_[i]) {
        step.color_vertices.push_back(v);
        step.colors.push_back(colors_[i]);
      }
    }
    for (std::size_t i = 0; i < material_.size(); ++i) {
      const std::uint32_t v = material_[i];
      if (v >= common_vertices) {
        if (mesh.has_materials()) step.tail.materials[v - common_vertices] = materials_[i];
      } else if (mesh.has_materials() && mesh.materials[v] != materials_[i]) {
        step.material_vertices.push_back(v);
        step.materials.push_back(materials_[i]);
      }
    }
    for (std::size_t i = 0; i < faces_.size(); ++i) {
      const std::uint32_t f = faces_[i];
      if (f >= common_faces) {
        step.tail.triangles[f - common_faces] = triangles_[i];
        if (uv_faces) step.tail.uv_triangles[f - common_faces] = uv_triangles_[i];
        if (per_face_textures) step.tail.face_textures[f - common_faces] = face_textures_[i];
        continue;
      }
      if (mesh.triangles[f] != triangles_[i] || (uv_faces && mesh.uv_triangles[f] != uv_triangles_[i])) {
        step.triangle_faces.push_back(f);
        step.triangles.push_back(triangles_[i]);
        if (uv_faces) step.uv_triangles.push_back(uv_triangles_[i]);
      }
      if (per_face_textures && mesh.face_textures[f] != face_textures_[i])
        barrier_ = "a group changed the texture of a face";
    }
    // A tail needs every cut-off entry, which keep_all gave it unless the mesh gained an array mid-group.
    const std::uint8_t needed = kGeometry | (mesh.has_colors() ? kColor : 0) | (mesh.has_materials() ? kMaterial : 0);
    for (std::size_t v = common_vertices; v < start_vertices_; ++v)
      if ((kept_[v] & needed) != needed) barrier_ = "a shrinking group the history cannot follow";
    for (std::size_t f = common_faces; f < start_faces_; ++f)
      if (!kept_face_[f]) barrier_ = "a shrinking group the history cannot follow";
    return step;
  }

  // Whether `recorded` (the newest step of a stack) undoes or redoes exactly what the group did: the group
  // changed nothing outside the step's entries, the mesh now holds the step's values there, and its counts.
  static bool explains(const paint::MeshDelta& recorded, const paint::MeshDelta& group, const Mesh& mesh) {
    if (recorded.vertex_count != mesh.vertex_count() || recorded.face_count != mesh.face_count() ||
        recorded.uv_count != mesh.uvs.size())
      return false;
    if (recorded.uv_count > group.uv_count) {
      const std::size_t from = group.uv_count, added = recorded.uv_count - group.uv_count;
      if (recorded.tail.uvs.size() != added) return false;
      for (std::size_t i = 0; i < added; ++i)
        if (mesh.uvs[from + i] != recorded.tail.uvs[i]) return false;
    }
    // Vertices and faces the step appended hold its tail.
    if (recorded.vertex_count > group.vertex_count) {
      const std::size_t from = group.vertex_count, added = recorded.vertex_count - group.vertex_count;
      if (recorded.tail.positions.size() != added) return false;
      for (std::size_t i = 0; i < added; ++i) {
        if (mesh.positions[from + i] != recorded.tail.positions[i]) return false;
        if (mesh.has_colors() &&
            (recorded.tail.colors.size() != added || mesh.colors[from + i] != recorded.tail.colors[i]))
          return false;
      }
    }
    if (recorded.face_count > group.face_count) {
      const std::size_t from = group.face_count, added = recorded.face_count - group.face_count;
      if (recorded.tail.triangles.size() != added) return false;
      for (std::size_t i = 0; i < added; ++i)
        if (mesh.triangles[from + i] != recorded.tail.triangles[i]) return false;
      if (mesh.has_uvs()) {
        if (recorded.tail.uv_triangles.size() != added) return false;
        for (std::size_t i = 0; i < added; ++i)
          if (mesh.uv_triangles[from + i] != recorded.tail.uv_triangles[i]) return false;
      }
    }
    auto covers = [](const std::vector<std::uint32_t>& entries, const std::vector<std::uint32_t>& changed) {
      std::vector<std::uint32_t> sorted = entries;
      std::sort(sorted.begin(), sorted.end());
      return std::all_of(changed.begin(), changed.end(),
                         [&](std::uint32_t i) { return std::binary_search(sorted.begin(), sorted.end(), i); });
    };
    if (!covers(recorded.color_vertices, group.color_vertices) ||
        !covers(recorded.material_vertices, group.material_vertices) ||
        !covers(recorded.geometry_vertices, group.geometry_vertices) ||
        !covers(recorded.triangle_faces, group.triangle_faces))
      return false;
    // The recorded step holds the values from before the step was done, which the undo restored.
    const std::size_t n = mesh.vertex_count(), f = mesh.face_count();
    for (std::size_t i = 0; i < recorded.color_vertices.size(); ++i)
      if (recorded.color_vertices[i] >= n || !mesh.has_colors() ||
          mesh.colors[recorded.color_vertices[i]] != recorded.colors[i])
        return false;
    for (std::size_t i = 0; i < recorded.material_vertices.size(); ++i)
      if (recorded.material_vertices[i] >= n || !mesh.has_materials() ||
          mesh.materials[recorded.material_vertices[i]] != recorded.materials[i])
        return false;
    for (std::size_t i = 0; i < recorded.geometry_vertices.size(); ++i) {
      const std::uint32_t v = recorded.geometry_vertices[i];
      if (v >= n || mesh.positions[v] != recorded.positions[i]) return false;
      if (!recorded.normals.empty() && (!mesh.has_normals() || mesh.normals[v] != recorded.normals[i])) return false;
    }
    for (std::size_t i = 0; i < recorded.triangle_faces.size(); ++i)
      if (recorded.triangle_faces[i] >= f || mesh.triangles[recorded.triangle_faces[i]] != recorded.triangles[i])
        return false;
    for (std::size_t i = 0; i < recorded.uv_triangles.size(); ++i)
      if (!mesh.has_uvs() || mesh.uv_triangles[recorded.triangle_faces[i]] != recorded.uv_triangles[i]) return false;
    return true;
  }

  void clear(std::uint64_t record, const std::string& why, JournalReplay& r) {
    history_.clear();
    r.history_cleared_at_record = record;
    r.history_note = "undo reaches back to record " + std::to_string(record) + " (" + why + ")";
  }

  void reset() {
    open_ = false;
    barrier_.clear();
    for (const auto* list : {&geometry_, &color_, &material_})
      for (const std::uint32_t v : *list) kept_[v] = 0;
    for (const std::uint32_t f : faces_) kept_face_[f] = false;
    geometry_.clear();
    positions_.clear();
    normals_.clear();
    color_.clear();
    colors_.clear();
    material_.clear();
    materials_.clear();
    faces_.clear();
    triangles_.clear();
    uv_triangles_.clear();
    face_textures_.clear();
    cut_uvs_.clear();
  }

  paint::UndoHistory& history_;
  bool open_ = false;
  std::string barrier_;
  std::size_t start_vertices_ = 0, start_faces_ = 0;
  // Texture coordinates at the group's start; the lowest count the group cut them to and the values cut
  // off below the start count ([uv_floor_, start_uvs_)).
  std::size_t start_uvs_ = 0, uv_floor_ = 0;
  bool start_uv_faces_ = false, start_face_textures_ = false;
  std::vector<Vec2f> cut_uvs_;
  std::vector<std::uint16_t> face_textures_;
  std::vector<std::uint8_t> kept_;  // kGeometry | kColor | kMaterial per vertex, set for the entries kept
  std::vector<bool> kept_face_;
  std::vector<std::uint32_t> geometry_, color_, material_, faces_;
  std::vector<Vec3f> positions_, normals_;
  std::vector<Rgba8> colors_;
  std::vector<Material> materials_;
  std::vector<Triangle> triangles_, uv_triangles_;
};

// The values of `vertices` in each array of `arrays`, array by array in bit order (delta and resize records).
void put_vertex_values(ByteWriter& w, const Mesh& mesh, std::uint8_t arrays,
                       const std::vector<std::uint32_t>& vertices) {
  if (arrays & mesh_arrays::positions)
    for (std::uint32_t v : vertices) w.put_bytes(mesh.positions[v].data(), 12);
  if (arrays & mesh_arrays::normals)
    for (std::uint32_t v : vertices) w.put_bytes(mesh.normals[v].data(), 12);
  if (arrays & mesh_arrays::colors)
    for (std::uint32_t v : vertices) w.put<Rgba8>(mesh.colors[v]);
  if (arrays & mesh_arrays::materials)
    for (std::uint32_t v : vertices) w.put<Material>(mesh.materials[v]);
}

// A curves record (type 6): checked (every vertex within the mesh as replayed so far, when there is one),
// then applied to `curves` when given; nothing changes when it is refused.
void apply_curve_record(ByteReader& in, const Mesh* mesh, CurveHistory* curves) {
  const auto op = in.get<std::uint8_t>("curve op");
  if (op < 1 || op > 4) in.fail("curve op " + std::to_string(op) + " is not 1 to 4");
  const std::size_t vertex_count = mesh ? mesh->vertex_count() : std::numeric_limits<std::size_t>::max();
  std::vector<CurveChain> chains;
  std::uint32_t removed = 0;
  if (static_cast<CurveOp>(op) == CurveOp::undo)
    removed = in.get<std::uint32_t>("curves removed");
  else
    chains = decode_curve_chains(in, vertex_count);
  if (!in.at_end()) in.fail("curves record has " + std::to_string(in.remaining()) + " bytes too many");
  if (static_cast<CurveOp>(op) == CurveOp::stroke && chains.empty()) in.fail("curve stroke adds no curve");
  if (!curves) return;
  std::vector<CurveChain>& network = curves->curves;
  switch (static_cast<CurveOp>(op)) {
    case CurveOp::stroke:
      curves->stroke(std::move(chains));
      break;
    case CurveOp::undo: {
      if (removed > network.size())
        in.fail("curve undo removes " + std::to_string(removed) + " curves of " + std::to_string(network.size()));
      const bool matches = !curves->undo.empty() && curves->undo.back().size() == removed &&
                           std::equal(curves->undo.back().begin(), curves->undo.back().end(),
                                      network.end() - static_cast<std::ptrdiff_t>(removed));
      if (matches) {
        curves->undo_stroke();
      } else {  // a step from before the save: the curves follow, the history starts here
        network.resize(network.size() - removed);
        curves->undo.clear();
        curves->redo.clear();
      }
      break;
    }
    case CurveOp::redo:
      if (!curves->redo.empty() && curves->redo.back() == chains) {
        curves->redo_stroke();
      } else {
        network.insert(network.end(), chains.begin(), chains.end());
        curves->undo.clear();
        curves->redo.clear();
      }
      break;
    case CurveOp::replace:
      curves->replace(std::move(chains));
      break;
  }
}

JournalReplay walk(std::span<const char> bytes, const std::filesystem::path& name, Mesh* mesh,
                   paint::UndoHistory* history, CurveHistory* curves) {
  JournalReplay r;
  r.header = read_journal_header(bytes, name);
  std::optional<HistoryRebuilder> rebuilder;
  if (mesh && history) rebuilder.emplace(*history);
  bool open_group = false;
  std::size_t at = kJournalHeaderBytes;
  while (at < bytes.size()) {
    std::string problem;
    const auto frame = next_frame(bytes, at, problem);
    if (!frame) {
      r.problem = problem;
      break;
    }
    try {
      ByteReader in(frame->payload, name, at + 5);
      const auto time_ns = in.get<std::int64_t>("record time");
      switch (frame->type) {
        case kDelta: {
          if (mesh) {
            const Delta d = decode_delta(in, *mesh);
            if (rebuilder) rebuilder->before_delta(d, *mesh);
            apply_delta(d, *mesh);
          }
          ++r.change_records;
          r.last_change_unix_ns = time_ns;
          open_group = true;
          break;
        }
        case kArrays:
          if (mesh) {
            if (rebuilder) {
              const Mesh before = *mesh;
              apply_arrays(in, *mesh);
              rebuilder->arrays_replaced(before, *mesh);
            } else {
              apply_arrays(in, *mesh);
            }
          }
          ++r.change_records;
          r.last_change_unix_ns = time_ns;
          open_group = true;
          break;
        case kResize:
          if (mesh) {
            const Resize resize = decode_resize(in, *mesh);
            if (rebuilder) rebuilder->before_resize(resize, *mesh);
            apply_resize(resize, *mesh);
          }
          ++r.change_records;
          r.last_change_unix_ns = time_ns;
          open_group = true;
          break;
        case kGroupEnd: {
          std::optional<GroupKind> kind;
          if (r.header.version >= 2) {
            const auto k = in.get<std::uint8_t>("group kind");
            if (k < 1 || k > 4) in.fail("group kind " + std::to_string(k) + " is not 1 to 4");
            kind = static_cast<GroupKind>(k);
          }
          if (!in.at_end()) in.fail("group end record has " + std::to_string(in.remaining()) + " bytes too many");
          if (rebuilder) rebuilder->end_group(kind, *mesh, r.records, r);
          ++r.groups;
          open_group = false;
          break;
        }
        case kSettings: {
          const auto text = in.get_bytes(in.remaining(), "settings");
          r.settings.assign(text.data(), text.size());
          ++r.settings_records;
          break;
        }
        case kCurves:
          apply_curve_record(in, mesh, curves);
          ++r.curve_records;
          break;
        default:
          in.fail("unknown record type " + std::to_string(frame->type));
      }
    } catch (const IoError& e) {
      r.problem = std::string("record not applied: ") + e.what();
      break;
    } catch (const ResourceLimit& e) {
      r.problem = std::string("record not applied: ") + e.what();
      break;
    }
    ++r.records;
    at += kFrameBytes + frame->payload.size();
  }
  r.good_bytes = at;
  r.dropped_bytes = bytes.size() - at;
  r.open_group = open_group;
  if (rebuilder && rebuilder->open()) rebuilder->end_group(GroupKind::stroke, *mesh, r.records, r);
  return r;
}

}  // namespace

JournalHeader read_journal_header(std::span<const char> bytes, const std::filesystem::path& name) {
  ByteReader in(bytes, name);
  if (bytes.size() < kJournalHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw IoError(name, "not a scanpaint journal (no SPJRNL header)", FileLocation{std::nullopt, 0});
  in.get_bytes(sizeof kMagic, "magic");
  const auto version = in.get<std::uint32_t>("version");
  if (version < kOldestJournalVersion || version > kJournalVersion)
    in.fail("journal version " + std::to_string(version) + " (this build reads " +
            std::to_string(kOldestJournalVersion) + " to " + std::to_string(kJournalVersion) + ")");
  const auto header_bytes = in.get<std::uint32_t>("header size");
  if (header_bytes != kJournalHeaderBytes) in.fail("journal header size " + std::to_string(header_bytes));
  JournalHeader h;
  h.version = version;
  h.project_id = in.get<std::uint64_t>("project id");
  h.base_mesh_hash = in.get<std::uint64_t>("base hash");
  h.base_vertex_count = in.get<std::uint64_t>("base vertex count");
  h.base_face_count = in.get<std::uint64_t>("base face count");
  h.created_unix_ns = in.get<std::int64_t>("creation time");
  in.get<std::uint32_t>("reserved");
  const auto stored = in.get<std::uint32_t>("header checksum");
  if (crc32(bytes.data(), kJournalHeaderBytes - 4) != stored)
    throw IoError(name, "journal header fails its checksum", FileLocation{std::nullopt, kJournalHeaderBytes - 4});
  return h;
}

JournalReplay scan_journal(std::span<const char> bytes, const std::filesystem::path& name) {
  return walk(bytes, name, nullptr, nullptr, nullptr);
}

JournalReplay replay_journal(std::span<const char> bytes, const std::filesystem::path& name, Mesh& mesh,
                             const ReplayOptions& options) {
  const JournalHeader header = read_journal_header(bytes, name);
  if (options.check_base &&
      (mesh_hash(mesh) != header.base_mesh_hash || mesh.vertex_count() != header.base_vertex_count ||
       mesh.face_count() != header.base_face_count))
    throw IoError(name,
                  "the journal was written for another saved state of the project's mesh (its base hash "
                  "differs); it cannot be replayed onto this one");
  return walk(bytes, name, &mesh, options.history, options.curves);
}

JournalWriter::JournalWriter(const std::filesystem::path& path, const JournalOptions& options)
    : path_(path), options_(options) {}

JournalBase JournalBase::of(std::uint64_t project_id, const Mesh& mesh) {
  return {project_id, session::mesh_hash(mesh), mesh.vertex_count(), mesh.face_count(), present_arrays(mesh),
          mesh.uvs.size()};
}

JournalWriter::JournalWriter(const std::filesystem::path& path, const JournalBase& base, const JournalOptions& options)
    : JournalWriter(path, options) {
  JournalHeader h;
  h.project_id = base.project_id;
  h.base_mesh_hash = base.mesh_hash;
  h.base_vertex_count = base.vertex_count;
  h.base_face_count = base.face_count;
  h.created_unix_ns = now_unix_ns();
  const std::string header = encode_header(h);

  std::string temp = path.string() + ".tmp-XXXXXX";
  const int fd = mkstemp(temp.data());
  if (fd < 0) throw IoError(path, "cannot create the journal: " + errno_text(errno));
  try {
    write_all(fd, header.data(), header.size(), path);
    if (::fsync(fd) != 0) throw IoError(path, "cannot create the journal: fsync: " + errno_text(errno));
    if (std::rename(temp.c_str(), path.c_str()) != 0)
      throw IoError(path, "cannot put the journal in place: " + errno_text(errno));
  } catch (...) {
    ::close(fd);
    ::unlink(temp.c_str());
    throw;
  }
  fsync_directory(path);
  fd_ = fd;
  good_size_ = header.size();
  vertex_count_ = base.vertex_count;
  face_count_ = base.face_count;
  uv_count_ = base.uv_count;
  arrays_ = base.arrays;
  stats_.bytes = good_size_;
  start_flusher();
}

std::unique_ptr<JournalWriter> JournalWriter::resume(const std::filesystem::path& path, std::uint64_t good_bytes,
                                                     const Mesh& current, const JournalOptions& options) {
  std::unique_ptr<JournalWriter> writer(new JournalWriter(path, options));
  JournalWriter& w = *writer;
  w.fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (w.fd_ < 0) throw IoError(path, "cannot reopen the journal: " + errno_text(errno));
  if (::ftruncate(w.fd_, static_cast<off_t>(good_bytes)) != 0 ||
      ::lseek(w.fd_, static_cast<off_t>(good_bytes), SEEK_SET) < 0 || ::fdatasync(w.fd_) != 0)
    throw IoError(path, "cannot cut the journal to its last good record: " + errno_text(errno));
  std::uint32_t version = 0;
  if (::pread(w.fd_, &version, 4, sizeof kMagic) != 4)
    throw IoError(path, "cannot read the journal's version: " + errno_text(errno));
  w.version_ = version;
  w.good_size_ = good_bytes;
  w.vertex_count_ = current.vertex_count();
  w.face_count_ = current.face_count();
  w.uv_count_ = current.uvs.size();
  w.arrays_ = present_arrays(current);
  w.stats_.bytes = good_bytes;
  w.start_flusher();
  return writer;
}

JournalWriter::~JournalWriter() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (flusher_.joinable()) flusher_.join();
  if (fd_ >= 0) {
    if (options_.sync) ::fdatasync(fd_);
    ::close(fd_);
  }
}

void JournalWriter::start_flusher() {
  if (options_.sync) flusher_ = std::thread([this] { flusher_loop(); });
}

void JournalWriter::flusher_loop() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, options_.sync_interval, [this] { return stop_; });
    if (!dirty_) continue;
    const auto oldest = oldest_unsynced_;
    dirty_ = false;
    lock.unlock();
    const auto started = std::chrono::steady_clock::now();
    const int rc = ::fdatasync(fd_);
    const int error = rc == 0 ? 0 : errno;
    lock.lock();
    ++stats_.syncs;
    stats_.max_sync_ms = std::max(stats_.max_sync_ms, ms_since(started));
    stats_.max_unsynced_ms = std::max(stats_.max_unsynced_ms, ms_since(oldest));
    if (error != 0 && sync_error_ == 0) sync_error_ = error;
  }
}

void JournalWriter::throw_if_failed() {
  std::lock_guard lock(mutex_);
  if (sync_error_ != 0) throw IoError(path_, "journal fdatasync failed: " + errno_text(sync_error_));
}

void JournalWriter::write_record(std::uint8_t type, const std::string& body) {
  throw_if_failed();
  if (body.size() + 8 > 0xFFFFFFFFull) throw IoError(path_, "journal record over 4 GiB");
  record_.clear();
  ByteWriter w(record_);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(body.size() + 8));
  w.put<std::uint8_t>(type);
  w.put<std::int64_t>(now_unix_ns());
  w.put_bytes(body.data(), body.size());
  w.put<std::uint32_t>(crc32(record_.data(), record_.size()));
  try {
    write_all(fd_, record_.data(), record_.size(), path_);
  } catch (const IoError&) {
    // A partial record would hide every later one from recovery: cut it off.
    if (::ftruncate(fd_, static_cast<off_t>(good_size_)) != 0 ||
        ::lseek(fd_, static_cast<off_t>(good_size_), SEEK_SET) < 0)
      throw IoError(path_, "journal write failed and the partial record could not be cut off: " + errno_text(errno));
    throw;
  }
  good_size_ += record_.size();
  std::lock_guard lock(mutex_);
  ++stats_.records;
  stats_.bytes = good_size_;
  if (!dirty_) {
    dirty_ = true;
    oldest_unsynced_ = std::chrono::steady_clock::now();
  }
}

void JournalWriter::write_arrays(const Mesh& mesh, bool full, std::uint8_t arrays) {
  std::string body;
  ByteWriter w(body);
  w.put<std::uint8_t>(full ? 1 : 0);
  encode_mesh_arrays(mesh, arrays, w);
  write_record(kArrays, body);
  vertex_count_ = mesh.vertex_count();
  face_count_ = mesh.face_count();
  uv_count_ = mesh.uvs.size();
  arrays_ = present_arrays(mesh);
}

void JournalWriter::sync_arrays(const Mesh& mesh) {
  const std::uint8_t now = present_arrays(mesh);
  if (mesh.vertex_count() != vertex_count_ || mesh.face_count() != face_count_ || mesh.uvs.size() != uv_count_ ||
      (arrays_ & ~now) != 0)
    write_arrays(mesh, true, mesh_arrays::all);
  else if (now != arrays_)
    write_arrays(mesh, false, static_cast<std::uint8_t>(now & ~arrays_));
}

void JournalWriter::append(const Mesh& mesh, const paint::ChangeSet& changes) {
  if (changes.topology) {
    append_resize(mesh, changes);
    return;
  }
  sync_arrays(mesh);
  if (changes.vertices.empty()) return;
  std::uint8_t arrays = present_arrays(mesh) & (mesh_arrays::colors | mesh_arrays::materials);
  if (changes.geometry) arrays |= present_arrays(mesh) & (mesh_arrays::positions | mesh_arrays::normals);
  std::string body;
  const std::size_t n = changes.vertices.size();
  body.reserve(5 + n * 34);
  ByteWriter w(body);
  w.put<std::uint8_t>(arrays);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(n));
  w.put_array(changes.vertices);
  for (std::uint32_t v : changes.vertices)
    if (v >= mesh.vertex_count()) throw InvalidInput("journal: changed vertex " + std::to_string(v) + " out of range");
  put_vertex_values(w, mesh, arrays, changes.vertices);
  write_record(kDelta, body);
}

void JournalWriter::append_resize(const Mesh& mesh, const paint::ChangeSet& changes) {
  // A resize record needs the same arrays as before and every appended vertex and face in the change set;
  // anything else (an array appeared or went away, a change set that does not list them) is journaled as
  // the whole mesh.
  // A textured mesh's record carries the texture coordinates too (split faces get new UVs, appended ones).
  const std::uint8_t arrays = present_arrays(mesh) & (kDeltaArrays | mesh_arrays::texcoords);
  bool complete = (present_arrays(mesh) == arrays_) && mesh.vertex_count() < std::numeric_limits<std::uint32_t>::max() &&
                  mesh.uvs.size() < std::numeric_limits<std::uint32_t>::max();
  if (complete) {
    std::size_t appended_vertices = 0, appended_faces = 0;
    for (const std::uint32_t v : changes.vertices) {
      if (v >= mesh.vertex_count()) complete = false;
      if (v >= vertex_count_) ++appended_vertices;
    }
    for (const std::uint32_t f : changes.triangles) {
      if (f >= mesh.face_count()) complete = false;
      if (f >= face_count_) ++appended_faces;
    }
    // Entries are unique (ChangeSet), so counting them is enough.
    if (mesh.vertex_count() > vertex_count_ && appended_vertices != mesh.vertex_count() - vertex_count_)
      complete = false;
    if (mesh.face_count() > face_count_ && appended_faces != mesh.face_count() - face_count_) complete = false;
  }
  if (!complete) {
    write_arrays(mesh, true, mesh_arrays::all);
    return;
  }
  std::string body;
  const std::size_t n = changes.vertices.size(), m = changes.triangles.size();
  body.reserve(25 + n * 36 + m * 16);
  ByteWriter w(body);
  w.put<std::uint64_t>(mesh.vertex_count());
  w.put<std::uint64_t>(mesh.face_count());
  w.put<std::uint8_t>(arrays);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(n));
  w.put_array(changes.vertices);
  put_vertex_values(w, mesh, arrays, changes.vertices);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(m));
  w.put_array(changes.triangles);
  for (std::uint32_t f : changes.triangles) w.put<Triangle>(mesh.triangles[f]);
  if (arrays & mesh_arrays::texcoords) {
    w.put<std::uint64_t>(mesh.uvs.size());
    for (std::size_t i = uv_count_; i < mesh.uvs.size(); ++i) w.put_bytes(mesh.uvs[i].data(), sizeof(Vec2f));
    w.put<std::uint8_t>(mesh.has_uvs() ? 1 : 0);
    if (mesh.has_uvs())
      for (std::uint32_t f : changes.triangles) w.put<Triangle>(mesh.uv_triangles[f]);
    w.put<std::uint8_t>(mesh.face_textures.empty() ? 0 : 1);
    if (!mesh.face_textures.empty())
      for (std::uint32_t f : changes.triangles) w.put<std::uint16_t>(mesh.face_textures[f]);
  }
  write_record(kResize, body);
  vertex_count_ = mesh.vertex_count();
  face_count_ = mesh.face_count();
  uv_count_ = mesh.uvs.size();
}

void JournalWriter::snapshot(const Mesh& mesh) { write_arrays(mesh, true, mesh_arrays::all); }

void JournalWriter::end_group(GroupKind kind) {
  if (version_ < 2) {
    write_record(kGroupEnd, {});  // a version-1 journal resumed after recovery stays version 1
    return;
  }
  write_record(kGroupEnd, std::string(1, static_cast<char>(kind)));
}

void JournalWriter::append_settings(std::string_view settings_json) {
  write_record(kSettings, std::string(settings_json));
}

void JournalWriter::append_curves(CurveOp op, std::span<const CurveChain> curves, std::uint32_t removed) {
  std::string body;
  ByteWriter w(body);
  w.put<std::uint8_t>(static_cast<std::uint8_t>(op));
  if (op == CurveOp::undo)
    w.put<std::uint32_t>(removed);
  else
    encode_curve_chains(curves, w);
  write_record(kCurves, body);
}

void JournalWriter::sync() {
  throw_if_failed();
  const auto started = std::chrono::steady_clock::now();
  if (::fdatasync(fd_) != 0) throw IoError(path_, "journal fdatasync failed: " + errno_text(errno));
  std::lock_guard lock(mutex_);
  ++stats_.syncs;
  stats_.max_sync_ms = std::max(stats_.max_sync_ms, ms_since(started));
  if (dirty_) stats_.max_unsynced_ms = std::max(stats_.max_unsynced_ms, ms_since(oldest_unsynced_));
  dirty_ = false;
}

JournalStats JournalWriter::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace scanpaint::session
