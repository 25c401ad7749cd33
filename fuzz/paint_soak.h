#pragma once
// The paint engine's soak: a step interpreter that turns a byte stream into a long painting session on a
// small mesh built in code, textured or not (every brush shape, fill, occlusion mode, glue, filter, solid, volume and image
// textures with refine, displacement pull and push with heavy splitting, undo and redo at any point, brush
// changes mid-stroke, strokes that leave the mesh, crash-and-recover and save through a Session), and checks
// the engine's invariants after every step. The bytes come from a seeded generator (tests/paint/soak_test.cpp,
// under ASan + UBSan in ctest) or from libFuzzer (fuzz/targets/paint_soak.cpp: structured fuzzing of edit
// sequences). A broken invariant throws SoakFailure naming the step and what broke.
//
// Invariants after every step:
//   - the mesh validates (every index in range, finite values) and its attribute arrays have its vertex count;
//     a textured mesh (SoakOptions::texturing) keeps texture coordinates for every face and a texture index
//     per face;
//   - no degenerate, duplicate or non-manifold face or edge beyond those of the input, the same components,
//     Euler characteristic and boundary loops (splits subdivide, never tear or fold), and the vertex and face
//     counts never fall below the input's (original vertices keep their indices);
//   - the change set names every vertex whose stored values changed, and every face whose triangle or UV
//     triangle changed (what the renderer and journal rely on);
//   - the canvas's incremental topology equals one rebuilt from scratch, its voxel hash answers radius
//     queries as brute force does, and its ray index (when it has one) answers rays, occlusion and closest
//     points as a freshly built one does;
// and at every save, and at the end: undo back to the last save is bit-identical to the mesh saved then (the
// input, before any save), and redo back is bit-identical to the mesh before the undos; a reopened session
// (the old one dropped without saving, its journal replayed) holds the mesh bit for bit. Bit-identical
// includes the texture coordinates, UV triangles, texture indices and textures.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/editable_topology.h"
#include "core/mesh.h"
#include "core/topology.h"
#include "core/voxel_hash.h"
#include "io/volume_file.h"
#include "paint/brush_file.h"
#include "paint/canvas.h"
#include "session/project.h"
#include "session/session.h"
#include "spatial/surface_query.h"
#include "support/test_meshes.h"

namespace scanpaint::soak {

struct SoakFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

//! Where the interpreter's choices come from: bytes of a fuzz input (exhausted at its end) or of a seeded
//! generator (never exhausted; the caller bounds the steps).
class SoakInput {
 public:
  explicit SoakInput(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  explicit SoakInput(std::uint64_t seed) : seeded_(true), rng_(seed) {}
  bool exhausted() const { return !seeded_ && at_ >= bytes_.size(); }
  std::uint8_t byte() {
    if (seeded_) return static_cast<std::uint8_t>(rng_() & 0xff);
    return at_ < bytes_.size() ? bytes_[at_++] : 0;
  }
  std::uint32_t below(std::uint32_t n) {  // in [0, n)
    const std::uint32_t v = (std::uint32_t{byte()} << 8) | byte();
    return n == 0 ? 0 : v % n;
  }
  float unit() { return static_cast<float>((std::uint32_t{byte()} << 8) | byte()) / 65535.0f; }
  float between(float lo, float hi) { return lo + (hi - lo) * unit(); }
  bool chance(int in_256) { return byte() < in_256; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
  bool seeded_ = false;
  std::mt19937_64 rng_;
};

struct SoakOptions {
  std::size_t max_steps = 2000;
  //! A fresh directory for the project, its journal and the texture files.
  std::filesystem::path dir;
  //! When the mesh grows past this many vertices the interpreter undoes instead of painting.
  std::size_t vertex_cap = 12000;
  //! Random queries per step against the rebuilt voxel hash and ray index.
  int queries = 24;
  //! Whether the mesh gets texture coordinates (two charts meeting at a seam) and two textures: never,
  //! always, or as a byte of the input says (the fuzz target).
  enum class Texturing { never, always, by_input } texturing = Texturing::never;
};

struct SoakReport {
  std::size_t steps = 0, samples = 0, off_mesh_samples = 0, strokes = 0, brush_changes = 0, undos = 0, redos = 0;
  std::size_t reopens = 0, saves = 0, displacing_samples = 0, refining_samples = 0, visible_samples = 0;
  std::size_t max_vertices = 0, max_faces = 0, max_uvs = 0;
};

namespace detail {

inline std::string fail_at(std::size_t step, const std::string& what) {
  return "soak step " + std::to_string(step) + ": " + what;
}

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Lighting coefficients appear (all default) when a brush first paints them and stay through undo: a mesh
// without them equals one whose coefficients are all the default.
inline bool same_materials(const Mesh& a, const Mesh& b) {
  const auto all_default = [](const Mesh& m) {
    return std::all_of(m.materials.begin(), m.materials.end(), [](const Material& x) { return x == kDefaultMaterial; });
  };
  if (a.materials.empty() != b.materials.empty()) return a.materials.empty() ? all_default(b) : all_default(a);
  return same_bytes(a.materials, b.materials);
}

inline bool same_mesh(const Mesh& a, const Mesh& b) {
  return same_bytes(a.positions, b.positions) && same_bytes(a.normals, b.normals) &&
         same_bytes(a.colors, b.colors) && same_materials(a, b) && a.triangles == b.triangles &&
         same_bytes(a.uvs, b.uvs) && a.uv_triangles == b.uv_triangles && a.face_textures == b.face_textures &&
         a.textures == b.textures;
}

inline std::string mesh_difference(const Mesh& a, const Mesh& b) {
  if (a.vertex_count() != b.vertex_count() || a.face_count() != b.face_count())
    return "counts " + std::to_string(a.vertex_count()) + "/" + std::to_string(a.face_count()) + " vs " +
           std::to_string(b.vertex_count()) + "/" + std::to_string(b.face_count());
  if (!same_bytes(a.positions, b.positions)) return "positions differ";
  if (!same_bytes(a.normals, b.normals)) return "normals differ";
  if (!same_bytes(a.colors, b.colors)) return "colours differ";
  if (!same_materials(a, b)) return "materials differ";
  if (a.triangles != b.triangles) return "triangles differ";
  if (a.uvs.size() != b.uvs.size()) return "texture coordinate counts " + std::to_string(a.uvs.size()) + " vs " +
                                            std::to_string(b.uvs.size());
  if (!same_bytes(a.uvs, b.uvs)) return "texture coordinates differ";
  if (a.uv_triangles != b.uv_triangles) return "uv triangles differ";
  if (a.face_textures != b.face_textures) return "face textures differ";
  if (a.textures != b.textures) return "textures differ";
  return "equal";
}

//! What the splitting brushes must keep: the shape of the surface's topology.
struct Shape {
  TopologyReport report;
  long long euler = 0;  // referenced vertices - edges + faces
  std::size_t boundary_loops = 0;
};

inline Shape shape_of(const Mesh& mesh, const Topology& topology) {
  Shape s;
  s.report = analyze_topology(mesh, topology);
  s.euler = static_cast<long long>(s.report.vertices - s.report.unreferenced_vertices) -
            static_cast<long long>(s.report.edges) + static_cast<long long>(s.report.faces);
  // Boundary loops: components of the graph of boundary edges (edges of one face: the two rows share one).
  std::vector<std::uint32_t> parent(mesh.vertex_count());
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&](std::uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<std::uint8_t> on_boundary(mesh.vertex_count(), 0);
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    const auto fv = topology.vertex_faces.row(v);
    for (const std::uint32_t w : topology.vertex_vertices.row(v)) {
      if (w <= v) continue;
      const auto fw = topology.vertex_faces.row(w);
      std::size_t shared = 0;
      for (std::size_t i = 0, j = 0; i < fv.size() && j < fw.size();) {
        if (fv[i] < fw[j]) {
          ++i;
        } else if (fw[j] < fv[i]) {
          ++j;
        } else {
          ++shared;
          ++i;
          ++j;
        }
      }
      if (shared != 1) continue;
      on_boundary[v] = on_boundary[w] = 1;
      parent[find(v)] = find(w);
    }
  }
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
    if (on_boundary[v] && find(v) == v) ++s.boundary_loops;
  return s;
}

inline Shape shape_of(const Mesh& mesh) { return shape_of(mesh, build_topology(mesh)); }

//! A small PNG (uncompressed deflate blocks), so the image texture brush reads a real file.
inline void write_test_png(const std::filesystem::path& path, int w, int h) {
  std::vector<unsigned char> raw;
  for (int y = 0; y < h; ++y) {
    raw.push_back(0);  // filter: none
    for (int x = 0; x < w; ++x) {
      raw.push_back(static_cast<unsigned char>(40 + 200 * x / w));
      raw.push_back(static_cast<unsigned char>(40 + 200 * y / h));
      raw.push_back(static_cast<unsigned char>(((x / 4 + y / 4) % 2) ? 230 : 30));
      raw.push_back(static_cast<unsigned char>((x + y) % 5 == 0 ? 0 : 255));  // some transparent pixels
    }
  }
  std::uint32_t crc_table[256];
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
    crc_table[n] = c;
  }
  const auto crc = [&](const std::string& bytes) {
    std::uint32_t c = 0xffffffffu;
    for (const char ch : bytes) c = crc_table[(c ^ static_cast<unsigned char>(ch)) & 0xff] ^ (c >> 8);
    return c ^ 0xffffffffu;
  };
  const auto be32 = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  std::string out = "\x89PNG\r\n\x1a\n";
  const auto chunk = [&](const std::string& type, const std::string& data) {
    out += be32(static_cast<std::uint32_t>(data.size()));
    out += type + data;
    out += be32(crc(type + data));
  };
  chunk("IHDR", be32(static_cast<std::uint32_t>(w)) + be32(static_cast<std::uint32_t>(h)) +
                    std::string{8, 6, 0, 0, 0});
  // zlib stream of stored blocks, then the Adler-32 of the raw bytes.
  std::string z = "\x78\x01";
  for (std::size_t at = 0; at < raw.size();) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
    const bool last = at + n == raw.size();
    z += static_cast<char>(last ? 1 : 0);
    z += static_cast<char>(n & 0xff);
    z += static_cast<char>(n >> 8);
    z += static_cast<char>(~n & 0xff);
    z += static_cast<char>((~n >> 8) & 0xff);
    z.append(reinterpret_cast<const char*>(raw.data() + at), n);
    at += n;
  }
  std::uint32_t a = 1, b = 0;
  for (const unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  z += be32((b << 16) | a);
  chunk("IDAT", z);
  chunk("IEND", "");
  std::ofstream(path, std::ios::binary).write(out.data(), static_cast<std::streamsize>(out.size()));
}

//! Texture coordinates by corner in two charts, split across the mesh's longest axis by each face's centroid
//! (each a planar map of the other two axes, side by side in [0, 1]²), so the vertices where the charts meet
//! are on a UV seam; two textures, faces alternating between them.
inline void give_texture_coordinates(Mesh& mesh) {
  const Aabb box = bounds(mesh);
  const Vec3f extent = box.extent().cwiseMax(Vec3f::Constant(1e-6f));
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (extent[a] > extent[axis]) axis = a;
  const int s = (axis + 1) % 3, t = (axis + 2) % 3;
  const float middle = 0.5f * (box.min[axis] + box.max[axis]);
  const auto n = static_cast<std::uint32_t>(mesh.vertex_count());
  mesh.uvs.clear();
  for (int chart = 0; chart < 2; ++chart)
    for (std::uint32_t v = 0; v < n; ++v) {
      const Vec3f q = (mesh.positions[v] - box.min).cwiseQuotient(extent);
      mesh.uvs.push_back(Vec2f(0.5f * q[s] + 0.5f * static_cast<float>(chart), q[t]));
    }
  mesh.uv_triangles.clear();
  mesh.face_textures.clear();
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const Triangle& tri = mesh.triangles[f];
    const float centroid = (mesh.positions[tri[0]][axis] + mesh.positions[tri[1]][axis] + mesh.positions[tri[2]][axis]) / 3.0f;
    const std::uint32_t offset = centroid < middle ? 0 : n;
    mesh.uv_triangles.push_back({tri[0] + offset, tri[1] + offset, tri[2] + offset});
    mesh.face_textures.push_back(static_cast<std::uint16_t>(f % 2));
  }
  for (int k = 0; k < 2; ++k) {
    Texture texture;
    texture.name = k == 0 ? "soak_a.png" : "soak_b.png";
    texture.width = 8 + 4 * k;
    texture.height = 6;
    for (int i = 0; i < texture.width * texture.height; ++i)
      texture.texels.push_back({static_cast<std::uint8_t>(i * 29 + k), static_cast<std::uint8_t>(i * 7), 200, 255});
    mesh.textures.push_back(std::move(texture));
  }
}

inline float mean_edge_length(const Mesh& mesh) {
  double total = 0;
  std::size_t n = 0;
  for (const Triangle& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      total += (mesh.positions[t[k]] - mesh.positions[t[(k + 1) % 3]]).cast<double>().norm();
      ++n;
    }
  return n ? static_cast<float>(total / static_cast<double>(n)) : 1.0f;
}

inline std::string json_color(SoakInput& in) {
  return "[" + std::to_string(in.byte()) + "," + std::to_string(in.byte()) + "," + std::to_string(in.byte()) +
         "," + std::to_string(in.chance(64) ? in.byte() : 255) + "]";
}

inline std::string json_vec(const Vec3f& v) {
  return "[" + std::to_string(v.x()) + "," + std::to_string(v.y()) + "," + std::to_string(v.z()) + "]";
}

}  // namespace detail

class PaintSoak {
 public:
  PaintSoak(SoakInput& in, const SoakOptions& options) : in_(in), options_(options) {
    std::filesystem::create_directories(options_.dir);
    project_path_ = options_.dir / "soak.scanpaint";
    detail::write_test_png(options_.dir / "image.png", 32, 24);
    io::RgbaVolume volume;
    volume.nx = 4;
    volume.ny = 3;
    volume.nz = 5;
    for (int i = 0; i < volume.nx * volume.ny * volume.nz; ++i)
      volume.voxels.push_back({static_cast<std::uint8_t>(i * 37), static_cast<std::uint8_t>(i * 11),
                               static_cast<std::uint8_t>(255 - i * 5), static_cast<std::uint8_t>(i % 3 ? 255 : 90)});
    io::write_volume_file(volume, options_.dir / "volume.vol");

    Mesh mesh;
    switch (in_.byte() % 5) {
      case 0: mesh = test::icosphere(2); break;
      case 1: mesh = test::grid_plane(12, 12, 0.1f); break;
      case 2: mesh = test::open_cone(16, 1.0f, 1.5f); break;
      case 3: mesh = test::two_components(); break;
      default: mesh = test::icosphere(3); break;
    }
    compute_vertex_normals(mesh);
    if (options_.texturing == SoakOptions::Texturing::always ||
        (options_.texturing == SoakOptions::Texturing::by_input && in_.chance(128)))
      detail::give_texture_coordinates(mesh);
    mesh.ensure_colors();
    if (in_.chance(128)) mesh.ensure_materials();
    if (in_.chance(128)) test::randomize_colors(mesh, in_.byte());
    session::Project project = session::new_project(std::move(mesh), options_.dir / "soak.ply");
    session_ = session::Session::create(std::move(project), project_path_, session_options());
    input_ = session_->mesh();
    saved_ = input_;
    input_shape_ = detail::shape_of(input_);
    diagonal_ = bounds(input_).diagonal();
    mean_edge_ = detail::mean_edge_length(input_);
    const Aabb box = bounds(input_);
    centre_ = 0.5f * (box.min + box.max);
  }

  const SoakReport& run() {
    for (report_.steps = 0; report_.steps < options_.max_steps && !in_.exhausted(); ++report_.steps) step();
    finish();
    return report_;
  }

  const Mesh& mesh() const { return session_->mesh(); }

 private:
  static session::SessionOptions session_options() {
    session::SessionOptions o;
    o.journal.sync = false;  // the soak never loses power: no fdatasync per record
    return o;
  }

  [[noreturn]] void fail(const std::string& what) const { throw SoakFailure(detail::fail_at(report_.steps, what)); }

  const paint::Canvas& canvas() const { return session_->canvas(); }

  void step() {
    const std::uint8_t op = in_.byte();
    if (mesh().vertex_count() > options_.vertex_cap && canvas().can_undo()) {
      apply_change([&]() -> const paint::ChangeSet& { return session_->undo(); });
      ++report_.undos;
      return;
    }
    if (op < 150) {
      sample();
    } else if (op < 170) {
      session_->end_stroke();
      check_invariants(nullptr, nullptr);
    } else if (op < 190) {
      change_brush();
    } else if (op < 215) {
      apply_change([&]() -> const paint::ChangeSet& { return session_->undo(); });
      ++report_.undos;
    } else if (op < 235) {
      apply_change([&]() -> const paint::ChangeSet& { return session_->redo(); });
      ++report_.redos;
    } else if (op < 249) {
      reopen();
    } else {
      save();
    }
    if (canvas().history().dropped() > 0) history_lost_ = true;
    report_.max_vertices = std::max(report_.max_vertices, mesh().vertex_count());
    report_.max_faces = std::max(report_.max_faces, mesh().face_count());
    report_.max_uvs = std::max(report_.max_uvs, mesh().uvs.size());
  }

  std::string brush_json() {
    const float d = diagonal_, e = mean_edge_;
    std::string j = "{";
    const int shape = in_.byte() % 3;
    const float radius = in_.between(0.03f, 0.25f) * d;
    if (shape == 0) {
      j += "\"shape\":\"sphere\",\"radius\":" + std::to_string(radius);
    } else if (shape == 1) {
      j += "\"shape\":\"cylinder\",\"radius\":" + std::to_string(radius) +
           ",\"length\":" + std::to_string(in_.between(0.02f, 0.4f) * d);
    } else {
      j += "\"shape\":\"cone\",\"angle_deg\":" + std::to_string(in_.between(5.0f, 80.0f)) +
           ",\"height\":" + std::to_string(in_.between(0.05f, 0.4f) * d);
    }
    static const char* const fills[] = {"flood", "volume"};
    static const char* const occlusions[] = {"facing", "visible", "none"};
    static const char* const filters[] = {"over", "blend", "distance"};
    static const char* const falloffs[] = {"linear", "smooth", "proportional"};
    j += std::string(",\"fill\":\"") + fills[in_.byte() % 2] + "\"";
    j += std::string(",\"occlusion\":\"") + occlusions[in_.byte() % 3] + "\"";
    j += std::string(",\"filter\":\"") + filters[in_.byte() % 3] + "\"";
    j += std::string(",\"falloff\":\"") + falloffs[in_.byte() % 3] + "\"";
    j += ",\"alpha\":" + std::to_string(in_.unit());
    if (in_.chance(80)) j += ",\"glue\":true";
    const int kind = in_.byte() % 8;
    if (kind == 0) {
      const char* direction = in_.chance(128) ? "pull" : "push";
      j += ",\"displace\":{\"amount\":" + std::to_string(in_.between(0.003f, 0.04f) * d) + ",\"direction\":\"" +
           direction + "\",\"max_edge_length\":" + std::to_string(in_.between(0.4f, 2.0f) * e) + "}";
    } else {
      static const char* const channels[] = {"\"color\"", "\"specular\"", "\"shininess\"",
                                             "[\"color\",\"specular\"]", "[\"color\",\"shininess\",\"specular\"]"};
      j += std::string(",\"channel\":") + channels[in_.byte() % 5];
      if (kind <= 3) {
        j += ",\"color\":" + detail::json_color(in_);
      } else if (kind == 4 || kind == 5) {
        static const char* const patterns[] = {"checker", "noise", "perlin", "marble"};
        j += std::string(",\"texture\":{\"kind\":\"") + patterns[in_.byte() % 4] +
             "\",\"scale\":" + std::to_string(in_.between(0.5f, 4.0f) * e) +
             ",\"offset\":" + detail::json_vec(Vec3f(in_.unit(), in_.unit(), in_.unit()) * e) +
             ",\"colors\":[" + detail::json_color(in_) + "," + detail::json_color(in_) +
             "],\"seed\":" + std::to_string(in_.byte()) + "}";
      } else if (kind == 6) {
        j += std::string(",\"texture\":{\"kind\":\"volume\",\"path\":\"volume.vol\",\"scale\":") +
             std::to_string(in_.between(0.5f, 3.0f) * e) +
             ",\"offset\":" + detail::json_vec(bounds(input_).min) + ",\"wrap\":\"" +
             (in_.chance(128) ? "tile" : "clamp") + "\"}";
      } else {
        const Vec3f n = Vec3f(in_.between(-1, 1), in_.between(-1, 1), in_.between(-1, 1)) + Vec3f(0, 0, 1e-3f);
        j += std::string(",\"texture\":{\"kind\":\"image\",\"path\":\"image.png\",\"wrap\":\"") +
             (in_.chance(128) ? "tile" : "clamp") + "\",\"plane\":{\"origin\":" + detail::json_vec(centre_) +
             ",\"normal\":" + detail::json_vec(n.normalized()) + ",\"width\":" + std::to_string(in_.between(0.05f, 1.0f) * d) +
             ",\"height\":" + std::to_string(in_.between(0.05f, 1.0f) * d) + "}}";
      }
      if (kind >= 4 && in_.chance(160)) j += ",\"refine\":true";
    }
    return j + "}";
  }

  void change_brush() {
    const std::string json = brush_json();
    paint::Brush brush;
    try {
      brush = paint::parse_brush_json(json, options_.dir / "soak-brush.json", diagonal_);
    } catch (const std::exception& e) {
      fail("the generated brush was refused: " + std::string(e.what()) + "\n" + json);
    }
    const Mesh before = mesh();
    session_->set_brush(brush);  // mid-stroke too: the stroke ends first
    ++report_.brush_changes;
    // Ending a stroke and changing the brush change no vertex (lighting coefficients may appear).
    if (!detail::same_bytes(before.positions, mesh().positions) || !detail::same_bytes(before.colors, mesh().colors) ||
        before.triangles != mesh().triangles)
      fail("changing the brush changed the mesh");
    check_invariants(nullptr, nullptr);
  }

  paint::BrushPose next_pose() {
    const Mesh& m = mesh();
    const float reach = std::max(1e-6f, 0.1f * diagonal_);
    if (last_tip_ && in_.chance(170)) {
      // Continue the stroke: a small step, sometimes a turn.
      const Vec3f step = Vec3f(in_.between(-1, 1), in_.between(-1, 1), in_.between(-1, 1)) * (0.3f * reach);
      const Vec3f tip = *last_tip_ + step;
      Vec3f dir = last_dir_ + 0.3f * Vec3f(in_.between(-1, 1), in_.between(-1, 1), in_.between(-1, 1));
      if (dir.norm() < 1e-3f) dir = last_dir_;
      return paint::BrushPose::pointing(tip, dir.normalized());
    }
    if (in_.chance(16)) {
      // Off the mesh entirely.
      ++report_.off_mesh_samples;
      const Vec3f far = centre_ + Vec3f(3, -2, 4).normalized() * (3.0f * diagonal_);
      return paint::BrushPose::pointing(far, Vec3f(in_.between(-1, 1), 1, in_.between(-1, 1)).normalized());
    }
    const std::uint32_t v = in_.below(static_cast<std::uint32_t>(m.vertex_count()));
    Vec3f n = m.normals[v];
    if (!(n.norm() > 0.5f)) n = Vec3f::UnitZ();
    const Vec3f tip = m.positions[v] + n * (in_.between(-0.3f, 1.0f) * reach);
    const Vec3f dir = (-n + 0.4f * Vec3f(in_.between(-1, 1), in_.between(-1, 1), in_.between(-1, 1))).normalized();
    return paint::BrushPose::pointing(tip, dir.allFinite() && dir.norm() > 0.5f ? dir : Vec3f(-n));
  }

  void sample() {
    const paint::BrushPose pose = next_pose();
    last_tip_ = pose.tip;
    last_dir_ = pose.direction();
    const paint::Brush& brush = canvas().brush();
    if (brush.displace) ++report_.displacing_samples;
    if (brush.refine) ++report_.refining_samples;
    if (brush.occlusion == paint::Occlusion::visible) ++report_.visible_samples;
    if (!canvas().in_stroke()) {
      ++report_.strokes;
      stroke_start_ = mesh();
    }
    ++report_.samples;
    const bool moves_geometry = brush.displace.has_value();
    apply_change([&]() -> const paint::ChangeSet& { return session_->paint(pose); }, !moves_geometry);
  }

  template <class Change>
  void apply_change(Change&& change, bool positions_fixed = false) {
    const Mesh before = mesh();
    const paint::ChangeSet& changes = change();
    const Mesh& after = mesh();
    if (positions_fixed) {
      const std::size_t n = std::min(before.vertex_count(), after.vertex_count());
      if (std::memcmp(before.positions.data(), after.positions.data(), n * sizeof(Vec3f)) != 0)
        fail("a painting sample moved existing vertices");
    }
    check_invariants(&before, &changes);
  }

  void check_invariants(const Mesh* before, const paint::ChangeSet* changes) {
    const Mesh& m = mesh();
    try {
      m.validate();
    } catch (const std::exception& e) {
      fail(std::string("invalid mesh: ") + e.what());
    }
    if (m.normals.size() != m.vertex_count() || m.colors.size() != m.vertex_count() ||
        (!m.materials.empty() && m.materials.size() != m.vertex_count()))
      fail("an attribute array does not have the vertex count");
    if (m.vertex_count() < input_.vertex_count() || m.face_count() < input_.face_count())
      fail("fewer vertices or faces than the input");
    if (m.has_uvs() != input_.has_uvs() || (m.has_uvs() && m.uv_triangles.size() != m.face_count()) ||
        m.face_textures.size() != (input_.face_textures.empty() ? 0 : m.face_count()) ||
        m.uvs.size() < input_.uvs.size() || m.textures != input_.textures)
      fail("the texture coordinates or textures lost step with the mesh");
    if (changes && before) check_change_set(*before, *changes);
    const Topology fresh = build_topology(m);
    const detail::Shape s = detail::shape_of(m, fresh);
    const TopologyReport& r = s.report, &r0 = input_shape_.report;
    if (r.nonmanifold_edges > r0.nonmanifold_edges) fail("a new non-manifold edge");
    if (r.degenerate_faces > r0.degenerate_faces) fail("a new degenerate face");
    if (r.duplicate_faces > r0.duplicate_faces) fail("a new duplicate face");
    if (r.components_with_faces != r0.components_with_faces) fail("the number of components changed");
    if (s.euler != input_shape_.euler) fail("the Euler characteristic changed (a tear or a fold)");
    if (s.boundary_loops != input_shape_.boundary_loops) fail("the number of boundary loops changed");
    check_index(fresh);
  }

  void check_change_set(const Mesh& before, const paint::ChangeSet& changes) {
    const Mesh& after = mesh();
    if ((before.vertex_count() != after.vertex_count() || before.face_count() != after.face_count()) &&
        !changes.topology)
      fail("counts changed but the change set says no topology change");
    std::vector<std::uint8_t> listed(after.vertex_count(), 0);
    for (const std::uint32_t v : changes.vertices) {
      if (v >= after.vertex_count()) fail("the change set names a vertex out of range");
      listed[v] = 1;
    }
    const std::size_t n = std::min(before.vertex_count(), after.vertex_count());
    const bool materials = before.materials.size() == before.vertex_count() && after.materials.size() == after.vertex_count();
    for (std::size_t v = 0; v < n; ++v) {
      const bool changed = std::memcmp(&before.positions[v], &after.positions[v], sizeof(Vec3f)) != 0 ||
                           std::memcmp(&before.normals[v], &after.normals[v], sizeof(Vec3f)) != 0 ||
                           before.colors[v] != after.colors[v] || (materials && before.materials[v] != after.materials[v]);
      if (changed && !listed[v]) fail("vertex " + std::to_string(v) + " changed but is not in the change set");
    }
    for (std::size_t v = n; v < after.vertex_count(); ++v)
      if (!listed[v]) fail("appended vertex " + std::to_string(v) + " is not in the change set");
    std::vector<std::uint8_t> face_listed(after.face_count(), 0);
    for (const std::uint32_t f : changes.triangles) {
      if (f >= after.face_count()) fail("the change set names a face out of range");
      face_listed[f] = 1;
    }
    const std::size_t faces = std::min(before.face_count(), after.face_count());
    for (std::size_t f = 0; f < faces; ++f)
      if (before.triangles[f] != after.triangles[f] && !face_listed[f])
        fail("face " + std::to_string(f) + " was rewritten but is not in the change set");
    if (before.has_uvs() && after.has_uvs())
      for (std::size_t f = 0; f < faces; ++f)
        if (before.uv_triangles[f] != after.uv_triangles[f] && !face_listed[f])
          fail("face " + std::to_string(f) + "'s texture coordinates changed but it is not in the change set");
    for (std::size_t f = faces; f < after.face_count(); ++f)
      if (!face_listed[f]) fail("appended face " + std::to_string(f) + " is not in the change set");
  }

  void check_index(const Topology& fresh) {
    const Mesh& m = mesh();
    const paint::Canvas& c = canvas();
    const EditableTopology& topology = c.topology();
    if (topology.vertex_count() != m.vertex_count()) fail("the topology has the wrong vertex count");
    for (std::uint32_t v = 0; v < m.vertex_count(); ++v) {
      const auto a = topology.faces(v), b = fresh.vertex_faces.row(v);
      const auto x = topology.neighbours(v), y = fresh.vertex_vertices.row(v);
      if (!std::equal(a.begin(), a.end(), b.begin(), b.end()) || !std::equal(x.begin(), x.end(), y.begin(), y.end()))
        fail("topology row of vertex " + std::to_string(v) + " differs from a rebuilt one");
    }
    const Aabb box = bounds(m);
    std::mt19937 rng(static_cast<std::uint32_t>(report_.steps));
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    const auto random_point = [&] {
      return Vec3f(box.min + box.extent().cwiseProduct(Vec3f(unit(rng), unit(rng), unit(rng))));
    };
    const float diagonal = box.diagonal();
    std::vector<std::uint32_t> got, want;
    for (int q = 0; q < options_.queries; ++q) {
      const Vec3f centre = random_point();
      const float r = diagonal * (0.02f + 0.3f * unit(rng));
      got.clear();
      want.clear();
      c.voxel_hash().query_radius(centre, r, got);
      std::sort(got.begin(), got.end());
      for (std::uint32_t v = 0; v < m.vertex_count(); ++v)
        if ((m.positions[v] - centre).squaredNorm() <= r * r) want.push_back(v);
      if (got != want) fail("the voxel hash answers a radius query unlike brute force");
    }
    // The ray index, when the brushes so far needed one (commits it, as the next visible sample would).
    const spatial::SurfaceQuery* incremental = const_cast<paint::Canvas&>(c).ray_index();
    if (!incremental) return;
    const spatial::SurfaceQuery rebuilt(m);
    for (int q = 0; q < options_.queries; ++q) {
      const Vec3f origin = random_point() + Vec3f::Constant(0.5f * diagonal) * (unit(rng) - 0.5f);
      const Vec3f target = random_point();
      const Vec3f direction = target - origin;
      if (direction.norm() < 1e-6f * diagonal) continue;
      const auto a = incremental->intersect(origin, direction), b = rebuilt.intersect(origin, direction);
      if (a.has_value() != b.has_value()) fail("the ray index finds a hit a rebuilt one does not (or not one it does)");
      if (a && std::abs(a->t - b->t) > 1e-5f * diagonal) fail("the ray index hits at another distance");
      if (incremental->occluded(origin, target, 0.0f) != rebuilt.occluded(origin, target, 0.0f))
        fail("the ray index answers an occlusion test unlike a rebuilt one");
      const auto ca = incremental->closest_point(origin), cb = rebuilt.closest_point(origin);
      if (ca.has_value() != cb.has_value() || (ca && std::abs(ca->distance - cb->distance) > 1e-5f * diagonal))
        fail("the ray index finds another closest point");
    }
  }

  //! Undo to the last save, then redo back: both ends bit for bit.
  void round_trip_history() {
    session_->end_stroke();
    const Mesh now = mesh();
    std::size_t undone = 0;
    while (canvas().can_undo()) {
      session_->undo();
      ++undone;
    }
    if (!detail::same_mesh(mesh(), saved_))
      fail("undo back to the last save is not bit-identical to it (" + detail::mesh_difference(mesh(), saved_) + ")");
    check_invariants(nullptr, nullptr);
    for (std::size_t i = 0; i < undone; ++i) session_->redo();
    if (!detail::same_mesh(mesh(), now))
      fail("redo after undoing everything is not bit-identical (" + detail::mesh_difference(mesh(), now) + ")");
    check_invariants(nullptr, nullptr);
  }

  //! Drops the session without saving and opens the project again: its journal is replayed. After a save
  //! the history starts afresh (it reaches back to the save only).
  void reopen(bool after_save = false) {
    const Mesh now = mesh();
    // Recovery finishes the open stroke as one undo step when it changed the mesh.
    const bool could_undo =
        !after_save && (canvas().history().can_undo() ||
                        (canvas().in_stroke() && stroke_start_ && !detail::same_mesh(now, *stroke_start_)));
    session_.reset();  // dropped without saving: the journal is what a crash leaves
    session_ = std::make_unique<session::Session>(project_path_, session_options());
    ++report_.reopens;
    if (!detail::same_mesh(mesh(), now))
      fail("the reopened session differs from the one dropped (" + detail::mesh_difference(mesh(), now) + ")");
    if (canvas().can_undo() != could_undo) fail("the reopened session lost (or gained) its undo history");
    last_tip_.reset();
    check_invariants(nullptr, nullptr);
  }

  void save() {
    // Undo history is checked against the last save first; keep the budgeted history within reach.
    if (history_complete()) round_trip_history();
    session_->save();
    saved_ = mesh();
    history_lost_ = false;
    ++report_.saves;
    reopen(/*after_save=*/true);
  }

  //! The undo history reaches back to the last save (nothing dropped for the budget).
  bool history_complete() const { return !history_lost_; }

  void finish() {
    if (history_complete()) round_trip_history();
    session_->end_stroke();
    reopen();
  }

  SoakInput& in_;
  SoakOptions options_;
  std::filesystem::path project_path_;
  std::unique_ptr<session::Session> session_;
  Mesh input_, saved_;
  detail::Shape input_shape_;
  float diagonal_ = 1, mean_edge_ = 1;
  Vec3f centre_ = Vec3f::Zero();
  bool history_lost_ = false;  // the undo budget dropped steps since the last save
  std::optional<Vec3f> last_tip_;
  std::optional<Mesh> stroke_start_;  // the mesh when the stroke in progress began
  Vec3f last_dir_ = -Vec3f::UnitZ();
  SoakReport report_;
};

}  // namespace scanpaint::soak
