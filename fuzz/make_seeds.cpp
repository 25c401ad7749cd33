// Writes the seed corpora under fuzz/corpus/<target>/ from real files: meshes built in code and a patch of
// the glmark2 bunny written by scanpaint's own writers, and device records, logs and JSON written by the
// modules' own encoders. Run from the fuzz build: fuzz_make_seeds <source>/fuzz/corpus
// The committed corpus is its output; rerun it when a format gains a feature worth seeding.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/mesh.h"
#include "io/formats.h"
#include "io/mesh_io.h"
#ifdef SCANPAINT_HAVE_TRACKING
#include "tracking/fastrak_protocol.h"
#include "tracking/opentrack_source.h"
#include "tracking/pose_log.h"
#endif
#ifdef SCANPAINT_HAVE_REGISTRATION
#include "registration/registration_file.h"
#endif
#ifdef SCANPAINT_HAVE_PAINT
#include "paint/brush_file.h"
#endif
#ifdef SCANPAINT_HAVE_SESSION
#include "fuzz/session_seeds.h"
#endif

namespace fs = std::filesystem;
using namespace scanpaint;

namespace {

fs::path g_root;

void put(const std::string& target, const std::string& name, std::string_view bytes) {
  const fs::path dir = g_root / target;
  fs::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string to_string(const io::MemorySink& sink) { return {sink.bytes().begin(), sink.bytes().end()}; }

Mesh tetrahedron() {
  Mesh m;
  m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.triangles = {{{0, 1, 2}}, {{0, 3, 1}}, {{0, 2, 3}}, {{1, 3, 2}}};
  return m;
}

Mesh cone(int n) {
  Mesh m;
  m.positions.push_back({0, 0, 1});
  for (int i = 0; i < n; ++i) {
    const float a = 6.2831853f * static_cast<float>(i) / static_cast<float>(n);
    m.positions.push_back({std::cos(a), std::sin(a), 0});
  }
  for (int i = 0; i < n; ++i)
    m.triangles.push_back({{0, static_cast<std::uint32_t>(1 + i), static_cast<std::uint32_t>(1 + (i + 1) % n)}});
  compute_vertex_normals(m);
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    m.colors.push_back({static_cast<std::uint8_t>(i * 37), static_cast<std::uint8_t>(255 - i * 11), 7, static_cast<std::uint8_t>(200 + i)});
  m.units = LengthUnit::mm;
  return m;
}

Mesh grid(int nx, int ny) {
  Mesh m;
  for (int y = 0; y <= ny; ++y)
    for (int x = 0; x <= nx; ++x) m.positions.push_back({0.25f * x, 0.5f * y, 0.01f * x * y});
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const auto v = static_cast<std::uint32_t>(y * (nx + 1) + x);
      const auto w = static_cast<std::uint32_t>(nx + 1);
      m.triangles.push_back({{v, v + 1, v + w + 1}});
      m.triangles.push_back({{v, v + w + 1, v + w}});
    }
  m.positions.push_back({9, 9, 9});  // unreferenced: must be kept
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    m.colors.push_back({static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i * 3), static_cast<std::uint8_t>(i * 7), 255});
    m.materials.push_back({static_cast<std::uint8_t>(i * 5), static_cast<std::uint8_t>(1 + i)});
  }
  m.units = LengthUnit::m;
  return m;
}

//! The first faces of the glmark2 bunny with their vertices renumbered in order of first use: real scan
//! geometry (irregular triangles, float noise) at a size the fuzzer can mutate quickly.
Mesh bunny_patch(std::size_t faces) {
  const Mesh bunny = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  Mesh m;
  std::unordered_map<std::uint32_t, std::uint32_t> renumber;
  for (std::size_t f = 0; f < faces && f < bunny.triangles.size(); ++f) {
    Triangle t;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t old = bunny.triangles[f][static_cast<std::size_t>(k)];
      auto [it, fresh] = renumber.try_emplace(old, static_cast<std::uint32_t>(m.positions.size()));
      if (fresh) m.positions.push_back(bunny.positions[old]);
      t[static_cast<std::size_t>(k)] = it->second;
    }
    m.triangles.push_back(t);
  }
  compute_vertex_normals(m);
  return m;
}

std::string ascii_stl(const Mesh& m) {
  std::string s = "solid seed\n";
  char line[256];
  for (const auto& t : m.triangles) {
    const Vec3f n = face_normal_weighted(m, t).normalized();
    std::snprintf(line, sizeof line, "  facet normal %g %g %g\n    outer loop\n", n.x(), n.y(), n.z());
    s += line;
    for (auto v : t) {
      std::snprintf(line, sizeof line, "      vertex %.9g %.9g %.9g\n", m.positions[v].x(), m.positions[v].y(), m.positions[v].z());
      s += line;
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid seed\n";
}

std::string binary_stl(const Mesh& m) {
  std::string s(80, ' ');
  std::memcpy(s.data(), "solid binary stl that starts like an ascii one", 47);
  const auto count = static_cast<std::uint32_t>(m.triangles.size());
  s.append(reinterpret_cast<const char*>(&count), 4);
  for (const auto& t : m.triangles) {
    const Vec3f n = face_normal_weighted(m, t).normalized();
    s.append(reinterpret_cast<const char*>(n.data()), 12);
    for (auto v : t) s.append(reinterpret_cast<const char*>(m.positions[v].data()), 12);
    s.append(2, '\0');
  }
  return s;
}

void mesh_seeds() {
  const std::map<std::string, Mesh> meshes{
      {"tetrahedron", tetrahedron()}, {"cone", cone(7)}, {"grid", grid(3, 2)}, {"bunny-patch", bunny_patch(60)}};
  for (const auto& [name, mesh] : meshes) {
    for (bool ascii : {false, true}) {
      io::WriteOptions options;
      options.ascii = ascii;
      const std::string suffix = ascii ? "-ascii" : "-binary";
      io::MemorySink ply, obj, off, glb;
      io::write_ply(mesh, ply, options);
      put("ply", name + suffix + ".ply", to_string(ply));
      if (ascii) {
        io::write_obj(mesh, obj, options);
        put("obj", name + ".obj", to_string(obj));
        io::write_off(mesh, off, options);
        put("off", name + ".off", to_string(off));
        put("stl", name + "-ascii.stl", ascii_stl(mesh));
      } else {
        io::write_glb(mesh, glb, options);
        put("glb", name + ".glb", to_string(glb));
        put("stl", name + "-binary.stl", binary_stl(mesh));
      }
    }
  }
  // Variants the writers never produce but real files contain.
  put("ply", "big-endian-quad.ply",
      std::string("ply\nformat binary_big_endian 1.0\ncomment units cm\nelement vertex 4\nproperty float x\n"
                  "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                  "end_header\n") +
          std::string("\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
                      "\x3f\x80\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
                      "\x3f\x80\x00\x00\x3f\x80\x00\x00\x00\x00\x00\x00"
                      "\x00\x00\x00\x00\x3f\x80\x00\x00\x00\x00\x00\x00"
                      "\x04\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00\x03",
                      65));
  put("ply", "ascii-extras.ply",
      "ply\nformat ascii 1.0\nobj_info scanned\nelement vertex 4\nproperty double x\nproperty double y\n"
      "property double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty float confidence\n"
      "element face 2\nproperty list uchar uint vertex_index\nproperty uchar flags\nelement edge 1\n"
      "property int vertex1\nproperty int vertex2\nend_header\n0 0 0 255 0 0 0.5\n1 0 0 0 255 0 1\n"
      "1 1 0 0 0 255 1\n0 1 0 9 9 9 0\n3 0 1 2 0\n3 0 2 3 1\n0 1\n");
  put("ply", "tristrips.ply",
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "element tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n"
      "6 0 1 2 3 -1 4\n");
  put("obj", "polygons.obj",
      "# quads, texture and normal indices, negative indices, groups\nmtllib none.mtl\no thing\nv 0 0 0\n"
      "v 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1 1 0 0\nvt 0 0\nvn 0 0 1\ng side\nusemtl red\ns 1\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\nf -1//1 -2//1 -3//1\nf 1 2 5\nl 1 2\n");
  put("off", "coff-float.off", "COFF\n# comment\n4 2 0\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n1 1 0 0 0 1 0.5\n"
                               "0 1 0 1 1 1 1\n4 0 1 2 3\n3 0 2 3\n");
  put("off", "off-one-line.off", "OFF 3 1 0\n0 0 0 1 0 0 0 1 0 3 0 1 2 255 0 0\n");
}

#ifdef SCANPAINT_HAVE_TRACKING
void tracking_seeds() {
  using namespace scanpaint::tracking;
  namespace fk = fastrak;
  // Fastrak target input: byte 0 selects format and output list (see targets/fastrak.cpp), the rest is the
  // serial stream.
  fk::Record r;
  r.station = 1;
  r.position = Eigen::Vector3d(12.25, -3.5, 4.75);
  fk::set_record_orientation(r, Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized())));
  r.stylus_pressed = true;
  const std::vector<std::vector<int>> lists{fk::default_output_list(), fk::driver_output_list(),
                                            {fk::item::position, fk::item::x_cosines, fk::item::y_cosines,
                                             fk::item::z_cosines, fk::item::space, fk::item::crlf}};
  for (std::size_t l = 0; l < lists.size(); ++l)
    for (fk::Format format : {fk::Format::ascii, fk::Format::binary}) {
      std::string stream(1, static_cast<char>(l * 2 + (format == fk::Format::binary ? 1 : 0)));
      stream += "garbage";
      for (int k = 0; k < 3; ++k) {
        r.station = 1 + k % 2;
        fk::encode_record(r, lists[l], format, stream);
      }
      stream += fk::encode_status_record({1, 8u, "3.0", "FASTRAK seed"});
      fk::encode_record(r, lists[l], format, stream);
      stream.resize(stream.size() - 5);  // a partial record at the end
      put("fastrak", "list" + std::to_string(l) + (format == fk::Format::binary ? "-binary" : "-ascii"), stream);
    }
  put("fastrak", "commands", std::string(1, '\x06') + "O1,2,11,16,1\rl1,1\r\nP\x19" "A1,0,0,0\rC");

  put("opentrack", "packet", std::string(encode_opentrack_packet({10.5, -2, 30, 45, -10, 5}).data(), kOpenTrackPacketBytes));
  put("opentrack", "short", std::string(encode_opentrack_packet({0, 0, 0, 0, 0, 0}).data(), 40));

  std::vector<PoseSample> samples;
  for (int i = 0; i < 6; ++i) {
    PoseSample s;
    s.t_s = i / 120.0;
    s.position = Eigen::Vector3d(1.0 * i, -2.5, 3.125);
    s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()));
    s.pressed = i % 2;
    s.station = 1 + (i % 3 == 2);
    samples.push_back(s);
  }
  put("pose_log", "multi-station.csv", format_pose_log(samples));
  samples.resize(3);
  for (auto& s : samples) s.station = 1;
  put("pose_log", "one-station.csv", format_pose_log(samples));
}
#endif

#ifdef SCANPAINT_HAVE_REGISTRATION
void registration_seeds() {
  registration::RegistrationRecord record;
  record.mesh_from_tracker.scale = 0.0254;
  record.mesh_from_tracker.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0, 1, 1).normalized()));
  record.mesh_from_tracker.translation = Eigen::Vector3d(0.1, -0.2, 0.3);
  record.rms = 0.021;
  record.rms_mm = 0.53;
  record.inlier_fraction = 0.98;
  record.iterations = 7;
  record.converged = true;
  record.method = "pairs+icp";
  record.timings_ms = {{"pairs", 0.01}, {"icp", 4.2}};
  record.mesh_units = LengthUnit::m;
  record.confidence = 0.93;
  record.warnings = {"few pairs"};
  put("reg_json", "full.json", registration::registration_to_json(record));
  put("reg_json", "sixteen-numbers.json",
      "{\"mesh_from_tracker\": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], \"rms\": 0, \"inlier_fraction\": 1,"
      " \"iterations\": 0, \"converged\": true, \"method\": \"pairs\", \"rms_mm\": null}");
}
#endif

#ifdef SCANPAINT_HAVE_PAINT
void brush_seeds() {
  put("brush_json", "cone.json",
      "{\"shape\": \"cone\", \"angle_deg\": 20, \"height\": 0.02, \"color\": [200, 30, 30, 255],\n"
      " \"filter\": \"distance\", \"falloff\": \"smooth\", \"alpha\": 0.8, \"fill\": \"volume\", \"occlusion\": \"visible\"}\n");
  put("brush_json", "cylinder.json", "{\"shape\": \"cylinder\", \"radius\": 0.5, \"length\": 2, \"glue\": true, \"color\": [1, 2, 3]}");
  put("brush_json", "empty.json", "{}");
  scanpaint::paint::Brush brush;
  brush.shape.kind = scanpaint::paint::BrushShapeKind::sphere;
  brush.shape.radius = 0.125f;
  brush.filter.kind = scanpaint::paint::FilterKind::blend;
  brush.filter.alpha = 0.25f;
  put("brush_json", "written.json", scanpaint::paint::brush_to_json(brush));
}
#endif

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds <corpus directory>\n");
    return 2;
  }
  g_root = argv[1];
  try {
    mesh_seeds();
#ifdef SCANPAINT_HAVE_TRACKING
    tracking_seeds();
#endif
#ifdef SCANPAINT_HAVE_REGISTRATION
    registration_seeds();
#endif
#ifdef SCANPAINT_HAVE_PAINT
    brush_seeds();
#endif
#ifdef SCANPAINT_HAVE_SESSION
    scanpaint::fuzz::session_seeds([](const std::string& target, const std::string& name, std::string_view bytes) {
      put(target, name, bytes);
    });
#endif
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
