#include "session/project.h"

#include <cmath>
#include <cstring>
#include <optional>
#include <span>
#include <nlohmann/json.hpp>
#include <random>

#include "core/errors.h"
#include "io/byte_sink.h"
#include "io/mapped_file.h"
#include "io/mesh_io.h"
#include "paint/brush_file.h"
#include "session/binary_io.h"
#include "session/crc32.h"
#include "session/hash.h"
#include "session/memory_budget.h"
#include "session/mesh_codec.h"

namespace scanpaint::session {
namespace {

using nlohmann::json;

constexpr char kProjectMagic[8] = {'S', 'P', 'P', 'R', 'O', 'J', '\r', '\n'};
constexpr std::uint32_t kMaxChunks = 64;

std::string hex64(std::uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

std::uint64_t fresh_id() {
  std::random_device device;
  return (static_cast<std::uint64_t>(device()) << 32) ^ device();
}

void put_chunk(ByteWriter& out, const char (&tag)[5], const std::string& payload) {
  std::string head;
  ByteWriter h(head);
  h.put_bytes(tag, 4);
  h.put<std::uint64_t>(payload.size());
  std::uint32_t crc = crc32(head.data(), head.size());
  crc = crc32(payload.data(), payload.size(), crc);
  out.put_bytes(head.data(), head.size());
  out.put_bytes(payload.data(), payload.size());
  out.put<std::uint32_t>(crc);
}

json tracker_to_json(const TrackerSettings& t) {
  const auto finite = [](double v, const char* what) {
    if (!std::isfinite(v)) throw InvalidInput(std::string("tracker setting ") + what + " is not finite");
    return v;
  };
  json j = {{"source", t.source},
            {"device", t.device},
            {"baud", t.baud},
            {"stylus_station", t.stylus_station},
            {"reference_station", nullptr},
            {"units", std::string(to_string(t.units))},
            {"tip_offset", nullptr},
            {"filter",
             {{"enabled", t.filter.enabled},
              {"position_min_cutoff_hz", finite(t.filter.position_min_cutoff_hz, "position_min_cutoff_hz")},
              {"position_beta", finite(t.filter.position_beta, "position_beta")},
              {"rotation_min_cutoff_hz", finite(t.filter.rotation_min_cutoff_hz, "rotation_min_cutoff_hz")},
              {"rotation_beta", finite(t.filter.rotation_beta, "rotation_beta")},
              {"derivative_cutoff_hz", finite(t.filter.derivative_cutoff_hz, "derivative_cutoff_hz")},
              {"reset_gap_s", finite(t.filter.reset_gap_s, "reset_gap_s")}}}};
  j["replay"] = {{"speed", finite(t.replay_speed, "replay_speed")}, {"loop", t.replay_loop}};
  const VirtualFastrakSettings& v = t.virtual_fastrak;
  j["virtual_fastrak"] = {{"hand", v.hand},
                          {"scan_count", v.scan_count},
                          {"inches_per_mesh_unit", finite(v.inches_per_mesh_unit, "inches_per_mesh_unit")},
                          {"rate_hz", finite(v.rate_hz, "rate_hz")},
                          {"noise_in", finite(v.noise_in, "noise_in")},
                          {"seed", v.seed}};
  if (const std::optional<int> r = t.reference_station) {
    if (*r < 1 || *r > 64 || *r == t.stylus_station)
      throw InvalidInput("tracker setting reference_station " + std::to_string(*r) +
                         " must be 1..64 and differ from the stylus station");
    j["reference_station"] = *r;
  }
  if (t.tip_offset) {
    if (!t.tip_offset->allFinite()) throw InvalidInput("tracker setting tip_offset is not finite");
    j["tip_offset"] = {(*t.tip_offset)[0], (*t.tip_offset)[1], (*t.tip_offset)[2]};
  }
  return j;
}

// Reading META: every access names its key in the error.
class MetaReader {
 public:
  explicit MetaReader(const std::filesystem::path& name) : name_(name) {}
  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw IoError(name_, "META key \"" + key + "\": " + message);
  }
  const json& field(const json& object, const std::string& key, const std::string& path) const {
    if (!object.is_object()) fail(path, "must be an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(path + key, "missing");
    return *it;
  }
  std::string string(const json& v, const std::string& key) const {
    if (!v.is_string()) fail(key, "must be a string, got " + v.dump());
    return v.get<std::string>();
  }
  std::uint64_t count(const json& v, const std::string& key) const {
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
      fail(key, "must be a non-negative integer, got " + v.dump());
    return v.get<std::uint64_t>();
  }
  int integer(const json& v, const std::string& key) const {
    if (!v.is_number_integer() || v.get<std::int64_t>() < -1000000000 || v.get<std::int64_t>() > 1000000000)
      fail(key, "must be an integer, got " + v.dump());
    return static_cast<int>(v.get<std::int64_t>());
  }
  double number(const json& v, const std::string& key) const {
    if (!v.is_number()) fail(key, "must be a number, got " + v.dump());
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(key, "must be finite");
    return d;
  }
  bool boolean(const json& v, const std::string& key) const {
    if (!v.is_boolean()) fail(key, "must be true or false, got " + v.dump());
    return v.get<bool>();
  }
  std::uint64_t hex(const json& v, const std::string& key) const {
    const std::string s = string(v, key);
    if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos)
      fail(key, "must be 16 lowercase hex digits, got " + v.dump());
    return std::stoull(s, nullptr, 16);
  }
  const std::filesystem::path& name() const { return name_; }

 private:
  std::filesystem::path name_;
};

TrackerSettings tracker_from_json(const json& j, const MetaReader& m) {
  TrackerSettings t;
  t.source = m.string(m.field(j, "source", "tracker."), "tracker.source");
  if (t.source != "none" && t.source != "fastrak" && t.source != "virtual_fastrak" && t.source != "opentrack" &&
      t.source != "replay" && t.source != "spec")
    m.fail("tracker.source",
           "must be none, fastrak, virtual_fastrak, opentrack, replay or spec, got \"" + t.source + "\"");
  t.device = m.string(m.field(j, "device", "tracker."), "tracker.device");
  t.baud = m.integer(m.field(j, "baud", "tracker."), "tracker.baud");
  t.stylus_station = m.integer(m.field(j, "stylus_station", "tracker."), "tracker.stylus_station");
  if (t.stylus_station < 1 || t.stylus_station > 64) m.fail("tracker.stylus_station", "must be 1..64");
  // Added within version 2: absent reads as none.
  if (const auto it = j.find("reference_station"); it != j.end() && !it->is_null()) {
    const int station = m.integer(*it, "tracker.reference_station");
    if (station < 1 || station > 64) m.fail("tracker.reference_station", "must be null or 1..64");
    if (station == t.stylus_station)
      m.fail("tracker.reference_station", "must differ from the stylus station " + std::to_string(station));
    t.reference_station = station;
  }
  try {
    t.units = parse_length_unit(m.string(m.field(j, "units", "tracker."), "tracker.units"));
  } catch (const InvalidInput& e) {
    m.fail("tracker.units", e.what());
  }
  const json& tip = m.field(j, "tip_offset", "tracker.");
  if (!tip.is_null()) {
    if (!tip.is_array() || tip.size() != 3) m.fail("tracker.tip_offset", "must be null or 3 numbers");
    t.tip_offset = Eigen::Vector3d(m.number(tip[0], "tracker.tip_offset"), m.number(tip[1], "tracker.tip_offset"),
                                   m.number(tip[2], "tracker.tip_offset"));
  }
  const json& f = m.field(j, "filter", "tracker.");
  t.filter.enabled = m.boolean(m.field(f, "enabled", "tracker.filter."), "tracker.filter.enabled");
  for (auto [key, target] : {std::pair{"position_min_cutoff_hz", &t.filter.position_min_cutoff_hz},
                             std::pair{"position_beta", &t.filter.position_beta},
                             std::pair{"rotation_min_cutoff_hz", &t.filter.rotation_min_cutoff_hz},
                             std::pair{"rotation_beta", &t.filter.rotation_beta},
                             std::pair{"derivative_cutoff_hz", &t.filter.derivative_cutoff_hz},
                             std::pair{"reset_gap_s", &t.filter.reset_gap_s}})
    *target = m.number(m.field(f, key, "tracker.filter."), std::string("tracker.filter.") + key);
  try {
    tracking::validate_one_euro_config(t.filter);
  } catch (const InvalidInput& e) {
    m.fail("tracker.filter", e.what());
  }
  // Version 2 keys; a version 1 file has none of them and keeps the defaults.
  if (j.contains("replay")) {
    const json& r = j["replay"];
    t.replay_speed = m.number(m.field(r, "speed", "tracker.replay."), "tracker.replay.speed");
    if (!(t.replay_speed > 0)) m.fail("tracker.replay.speed", "must be positive");
    t.replay_loop = m.boolean(m.field(r, "loop", "tracker.replay."), "tracker.replay.loop");
  }
  if (j.contains("virtual_fastrak")) {
    const json& v = j["virtual_fastrak"];
    const std::string p = "tracker.virtual_fastrak.";
    VirtualFastrakSettings& s = t.virtual_fastrak;
    s.hand = m.string(m.field(v, "hand", p), p + "hand");
    if (s.hand != "scan" && s.hand != "idle") m.fail(p + "hand", "must be scan or idle, got \"" + s.hand + "\"");
    const std::uint64_t count = m.count(m.field(v, "scan_count", p), p + "scan_count");
    if (count < 10 || count > 10000000) m.fail(p + "scan_count", "must be 10..10000000");
    s.scan_count = static_cast<std::uint32_t>(count);
    s.inches_per_mesh_unit = m.number(m.field(v, "inches_per_mesh_unit", p), p + "inches_per_mesh_unit");
    if (s.inches_per_mesh_unit < 0) m.fail(p + "inches_per_mesh_unit", "must not be negative");
    s.rate_hz = m.number(m.field(v, "rate_hz", p), p + "rate_hz");
    if (!(s.rate_hz > 0) || s.rate_hz > 10000) m.fail(p + "rate_hz", "must be in (0, 10000]");
    s.noise_in = m.number(m.field(v, "noise_in", p), p + "noise_in");
    if (s.noise_in < 0) m.fail(p + "noise_in", "must not be negative");
    s.seed = m.count(m.field(v, "seed", p), p + "seed");
  }
  return t;
}

// The render module's names (render/camera.h), repeated here because session/ is below render/.
bool is_up_axis_name(const std::string& name) {
  for (const char* axis : {"x", "-x", "y", "-y", "z", "-z"})
    if (name == axis) return true;
  return false;
}

json view_to_json(const ViewSettings& v) {
  if (!is_up_axis_name(v.up_axis)) throw InvalidInput("view setting up_axis \"" + v.up_axis + "\" is not x, y, z, -x, -y or -z");
  return {{"up", v.up_axis}};
}

ViewSettings view_from_json(const json& object, const MetaReader& m) {
  ViewSettings v;
  const auto it = object.find("view");
  if (it == object.end()) return v;  // written before the key existed: +Y up
  v.up_axis = m.string(m.field(*it, "up", "view."), "view.up");
  if (!is_up_axis_name(v.up_axis)) m.fail("view.up", "must be x, y, z, -x, -y or -z, got \"" + v.up_axis + "\"");
  return v;
}

// BRUSH.json has no keys for the channels yet, so a project stores them beside it.
json brush_to_project_json(const paint::Brush& brush) {
  paint::Brush colour_only = brush;
  colour_only.channels = paint::Channels{};
  json j = json::parse(paint::brush_to_json(colour_only));
  j["channels"] = {
      {"color", brush.channels.color}, {"specular", brush.channels.specular}, {"shininess", brush.channels.shininess}};
  return j;
}

json settings_to_json(const Project& p) {
  json brushes = json::array();
  for (const auto& brush : p.brushes) brushes.push_back(brush_to_project_json(brush));
  if (!p.brushes.empty() ? p.active_brush >= p.brushes.size() : p.active_brush != 0)
    throw InvalidInput("project: active_brush " + std::to_string(p.active_brush) + " out of range (" +
                       std::to_string(p.brushes.size()) + " brushes)");
  return {{"registration", p.registration ? json::parse(registration::registration_to_json(*p.registration)) : json(nullptr)},
          {"brushes", brushes},
          {"active_brush", p.active_brush},
          {"tracker", tracker_to_json(p.tracker)},
          {"view", view_to_json(p.view)}};
}

std::string encode_meta(const Project& p) {
  json meta = settings_to_json(p);
  meta["format"] = "scanpaint-project";
  meta["version"] = kProjectVersion;
  meta["id"] = hex64(p.id);
  meta["mesh"] = {{"source", p.mesh_source.string()},
                  {"source_hash", hex64(p.mesh_source_hash)},
                  {"source_bytes", p.mesh_source_bytes},
                  {"vertices", p.mesh.vertex_count()},
                  {"faces", p.mesh.face_count()}};
  // Optional (added within version 2): a project without it has no shift, and older builds skip it.
  if (p.mesh.global_shift != Vec3d::Zero()) {
    if (!p.mesh.global_shift.allFinite()) throw InvalidInput("project: the mesh's global shift is not finite");
    meta["mesh"]["global_shift"] = {p.mesh.global_shift.x(), p.mesh.global_shift.y(), p.mesh.global_shift.z()};
  }
  return meta.dump(2);
}

// Reads the settings keys of `object` into a copy of p's settings; p changes only when all are good.
void settings_from_json(const json& object, const MetaReader& m, Project& p) {
  std::optional<registration::RegistrationRecord> registration;
  std::vector<paint::Brush> brushes;
  const json& reg = m.field(object, "registration", "");
  if (!reg.is_null()) {
    if (!reg.is_object()) m.fail("registration", "must be null or a REG.json object");
    try {
      registration = registration::parse_registration_json(reg.dump(), m.name());
    } catch (const IoError& e) {
      m.fail("registration", e.detail());
    }
  }
  const json& list = m.field(object, "brushes", "");
  if (!list.is_array()) m.fail("brushes", "must be an array");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string key = "brushes[" + std::to_string(i) + "]";
    if (!list[i].is_object()) m.fail(key, "must be a BRUSH.json object");
    json brush_json = list[i];
    paint::Channels channels;
    if (const auto it = brush_json.find("channels"); it != brush_json.end()) {
      channels.color = m.boolean(m.field(*it, "color", key + ".channels."), key + ".channels.color");
      channels.specular = m.boolean(m.field(*it, "specular", key + ".channels."), key + ".channels.specular");
      channels.shininess = m.boolean(m.field(*it, "shininess", key + ".channels."), key + ".channels.shininess");
      brush_json.erase("channels");
    }
    try {
      // Brushes are written with every size given, so the reference length is never used.
      paint::Brush brush = paint::parse_brush_json(brush_json.dump(), m.name(), 1.0f);
      brush.channels = channels;
      paint::validate_brush(brush);
      brushes.push_back(std::move(brush));
    } catch (const IoError& e) {
      m.fail(key, e.detail());
    } catch (const InvalidInput& e) {
      m.fail(key, e.what());
    }
  }
  const std::size_t active = m.count(m.field(object, "active_brush", ""), "active_brush");
  if (!brushes.empty() ? active >= brushes.size() : active != 0)
    m.fail("active_brush", std::to_string(active) + " out of range (" + std::to_string(brushes.size()) + " brushes)");
  TrackerSettings tracker = tracker_from_json(m.field(object, "tracker", ""), m);
  ViewSettings view = view_from_json(object, m);
  p.registration = std::move(registration);
  p.brushes = std::move(brushes);
  p.active_brush = active;
  p.tracker = std::move(tracker);
  p.view = std::move(view);
}

void decode_meta(std::string_view text, const std::filesystem::path& name, std::uint64_t offset, Project& p,
                 std::uint64_t& vertices, std::uint64_t& faces) {
  json meta;
  try {
    meta = json::parse(text);
  } catch (const json::parse_error& e) {
    throw IoError(name, std::string("META is not JSON: ") + e.what(),
                  FileLocation{std::nullopt, offset + (e.byte > 0 ? e.byte - 1 : 0)});
  } catch (const json::exception& e) {  // not a parse_error: a number too large for a double
    throw IoError(name, std::string("META is not JSON: ") + e.what(), FileLocation{std::nullopt, offset});
  }
  const MetaReader m(name);
  if (m.string(m.field(meta, "format", ""), "format") != "scanpaint-project")
    m.fail("format", "must be \"scanpaint-project\"");
  const auto version = m.count(m.field(meta, "version", ""), "version");
  if (version < kOldestProjectVersion || version > kProjectVersion)
    m.fail("version", "project version " + std::to_string(version) + " (this build reads " +
                          std::to_string(kOldestProjectVersion) + " to " + std::to_string(kProjectVersion) + ")");
  p.id = m.hex(m.field(meta, "id", ""), "id");
  const json& mesh = m.field(meta, "mesh", "");
  p.mesh_source = m.string(m.field(mesh, "source", "mesh."), "mesh.source");
  p.mesh_source_hash = m.hex(m.field(mesh, "source_hash", "mesh."), "mesh.source_hash");
  p.mesh_source_bytes = m.count(m.field(mesh, "source_bytes", "mesh."), "mesh.source_bytes");
  vertices = m.count(m.field(mesh, "vertices", "mesh."), "mesh.vertices");
  faces = m.count(m.field(mesh, "faces", "mesh."), "mesh.faces");
  if (const auto shift = mesh.find("global_shift"); shift != mesh.end()) {
    if (!shift->is_array() || shift->size() != 3) m.fail("mesh.global_shift", "must be an array of 3 numbers");
    for (int k = 0; k < 3; ++k) p.mesh.global_shift[k] = m.number((*shift)[k], "mesh.global_shift");
  }

  settings_from_json(meta, m, p);
}

}  // namespace

std::string encode_project(const Project& project) {
  project.mesh.validate();
  std::string mesh_payload;
  ByteWriter mesh_writer(mesh_payload);
  encode_mesh_arrays(project.mesh, mesh_arrays::all, mesh_writer);
  std::string out;
  ByteWriter w(out);
  w.put_bytes(kProjectMagic, sizeof kProjectMagic);
  w.put<std::uint32_t>(kProjectVersion);
  w.put<std::uint32_t>(project.curves.empty() ? 2 : 3);
  put_chunk(w, "META", encode_meta(project));
  put_chunk(w, "MESH", mesh_payload);
  if (!project.curves.empty()) {
    validate_curves(project.curves, project.mesh);
    std::string curves_payload;
    ByteWriter curves_writer(curves_payload);
    encode_curve_chains(project.curves, curves_writer);
    put_chunk(w, "CURV", curves_payload);
  }
  return out;
}

Project decode_project(std::span<const char> bytes, const std::filesystem::path& name) {
  ByteReader in(bytes, name);
  if (bytes.size() < sizeof kProjectMagic || std::memcmp(bytes.data(), kProjectMagic, sizeof kProjectMagic) != 0)
    throw IoError(name, "not a scanpaint project (no SPPROJ header)", FileLocation{std::nullopt, 0});
  in.get_bytes(sizeof kProjectMagic, "magic");
  const auto version = in.get<std::uint32_t>("version");
  if (version < kOldestProjectVersion || version > kProjectVersion)
    in.fail("project version " + std::to_string(version) + " (this build reads " +
            std::to_string(kOldestProjectVersion) + " to " + std::to_string(kProjectVersion) + ")");
  const auto chunks = in.get<std::uint32_t>("chunk count");
  if (chunks > kMaxChunks) in.fail(std::to_string(chunks) + " chunks (at most " + std::to_string(kMaxChunks) + ")");

  Project p;
  bool have_meta = false, have_mesh = false;
  std::uint64_t meta_vertices = 0, meta_faces = 0;
  std::optional<std::span<const char>> curves_payload;  // read once the mesh is known
  std::uint64_t curves_offset = 0;
  for (std::uint32_t c = 0; c < chunks; ++c) {
    const std::uint64_t start = in.file_offset();
    const auto tag_bytes = in.get_bytes(4, "chunk tag");
    const std::string tag(tag_bytes.data(), 4);
    const auto length = in.get<std::uint64_t>("chunk length");
    if (length > in.remaining() || in.remaining() - length < 4)
      in.fail("chunk " + std::string(1, '"') + tag + "\" of " + std::to_string(length) + " bytes does not fit in the " +
              std::to_string(in.remaining()) + " bytes left");
    const auto payload = in.get_bytes(static_cast<std::size_t>(length), "chunk payload");
    const auto stored = in.get<std::uint32_t>("chunk checksum");
    if (crc32(bytes.data() + start, 12 + payload.size()) != stored)
      throw IoError(name, "chunk \"" + tag + "\" fails its checksum", FileLocation{std::nullopt, start});
    const std::uint64_t payload_offset = start + 12;
    if (tag == "META") {
      if (have_meta) throw IoError(name, "two META chunks", FileLocation{std::nullopt, start});
      decode_meta(std::string_view(payload.data(), payload.size()), name, payload_offset, p, meta_vertices, meta_faces);
      have_meta = true;
    } else if (tag == "MESH") {
      if (have_mesh) throw IoError(name, "two MESH chunks", FileLocation{std::nullopt, start});
      ByteReader mesh_in(payload, name, payload_offset);
      const DecodedArrays d = decode_mesh_arrays(mesh_in, p.mesh, true);
      if (!mesh_in.at_end())
        mesh_in.fail("MESH chunk has " + std::to_string(mesh_in.remaining()) + " bytes after its arrays");
      if (!(d.arrays & mesh_arrays::positions) || !(d.arrays & mesh_arrays::triangles))
        throw IoError(name, "MESH chunk lacks positions or triangles", FileLocation{std::nullopt, payload_offset});
      try {
        p.mesh.validate();
      } catch (const InvalidInput& e) {
        throw IoError(name, std::string("MESH chunk: ") + e.what(), FileLocation{std::nullopt, payload_offset});
      }
      have_mesh = true;
    } else if (tag == "CURV") {
      if (curves_payload) throw IoError(name, "two CURV chunks", FileLocation{std::nullopt, start});
      curves_payload = payload;
      curves_offset = payload_offset;
    }
  }
  if (!in.at_end()) in.fail(std::to_string(in.remaining()) + " bytes after the last chunk");
  if (!have_meta) throw IoError(name, "no META chunk");
  if (!have_mesh) throw IoError(name, "no MESH chunk");
  if (meta_vertices != p.mesh.vertex_count() || meta_faces != p.mesh.face_count())
    throw IoError(name, "META says " + std::to_string(meta_vertices) + " vertices and " + std::to_string(meta_faces) +
                            " faces, the MESH chunk holds " + std::to_string(p.mesh.vertex_count()) + " and " +
                            std::to_string(p.mesh.face_count()));
  if (curves_payload) {
    ByteReader curves_in(*curves_payload, name, curves_offset);
    p.curves = decode_curve_chains(curves_in, p.mesh.vertex_count());
    if (!curves_in.at_end())
      curves_in.fail("CURV chunk has " + std::to_string(curves_in.remaining()) + " bytes after its curves");
    try {
      validate_curves(p.curves, p.mesh);
    } catch (const InvalidInput& e) {
      throw IoError(name, std::string("CURV chunk: ") + e.what(), FileLocation{std::nullopt, curves_offset});
    }
  }
  return p;
}

Project new_project(const std::filesystem::path& mesh_path) {
  const io::MeshFormat format = io::format_from_extension(mesh_path);
  const io::MappedFile file(mesh_path);
  Project p;
  p.id = fresh_id();
  p.mesh_source = std::filesystem::absolute(mesh_path);
  p.mesh_source_bytes = file.bytes().size();
  p.mesh_source_hash = hash64(file.bytes().data(), file.bytes().size());
  io::ReadOptions options;  // the images and MTL files a textured mesh names are beside it
  options.external_files = mesh_path.parent_path().empty() ? std::filesystem::path(".") : mesh_path.parent_path();
  p.mesh = io::read_mesh_from_memory(file.bytes(), format, mesh_path, options);
  check_mesh_fits(p.mesh.vertex_count(), p.mesh.face_count(), mesh_path.string());
  return p;
}

Project new_project(Mesh mesh, const std::filesystem::path& source) {
  check_mesh_fits(mesh.vertex_count(), mesh.face_count(), source.string());
  Project p;
  p.id = fresh_id();
  p.mesh_source = source;
  p.mesh = std::move(mesh);
  return p;
}

std::string encode_settings(const Project& project) { return settings_to_json(project).dump(); }

void decode_settings(std::string_view text, const std::filesystem::path& name, Project& project) {
  json settings;
  try {
    settings = json::parse(text);
  } catch (const json::parse_error& e) {
    throw IoError(name, std::string("settings are not JSON: ") + e.what());
  } catch (const json::exception& e) {
    throw IoError(name, std::string("settings are not JSON: ") + e.what());
  }
  settings_from_json(settings, MetaReader(name), project);
}

void save_project(const Project& project, const std::filesystem::path& path) {
  std::string bytes;
  try {
    bytes = encode_project(project);
  } catch (const InvalidInput& e) {
    throw IoError(path, std::string("project not saved: ") + e.what());
  }
  io::write_file_atomically(path, bytes);
}

Project load_project(const std::filesystem::path& path) {
  const io::MappedFile file(path);
  return decode_project(file.bytes(), path);
}

bool source_unchanged(const Project& project) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(project.mesh_source, error)) return false;
  try {
    const io::MappedFile file(project.mesh_source);
    return file.bytes().size() == project.mesh_source_bytes &&
           hash64(file.bytes().data(), file.bytes().size()) == project.mesh_source_hash;
  } catch (const IoError&) {
    return false;
  }
}

}  // namespace scanpaint::session
