#include "paint/brush_file.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "core/errors.h"
#include "core/text.h"
#include "io/image_file.h"
#include "io/volume_file.h"
#include "paint/image_texture.h"
#include "paint/solid_texture.h"

namespace scanpaint::paint {
namespace {

using nlohmann::json;

[[noreturn]] void bad_key(const std::filesystem::path& name, const std::string& key, const std::string& message) {
  throw IoError(name, "key \"" + key + "\": " + message);
}

float number(const json& value, const std::filesystem::path& name, const std::string& key) {
  if (!value.is_number()) bad_key(name, key, "must be a number, got " + value.dump());
  const double d = value.get<double>();
  if (!std::isfinite(d) || std::abs(d) > 1e30) bad_key(name, key, "must be a finite number, got " + value.dump());
  return static_cast<float>(d);
}

float positive(const json& value, const std::filesystem::path& name, const std::string& key) {
  const float f = number(value, name, key);
  if (!(f > 0.0f)) bad_key(name, key, "must be positive, got " + value.dump());
  return f;
}

template <class Enum, std::size_t N>
Enum choice(const json& value, const std::filesystem::path& name, const std::string& key,
            const std::pair<const char*, Enum> (&options)[N]) {
  std::string allowed;
  for (const auto& [text, e] : options) allowed += (allowed.empty() ? "" : ", ") + std::string(text);
  if (!value.is_string()) bad_key(name, key, "must be one of " + allowed + ", got " + value.dump());
  const std::string& s = value.get_ref<const std::string&>();
  for (const auto& [text, e] : options)
    if (s == text) return e;
  bad_key(name, key, "must be one of " + allowed + ", got \"" + s + "\"");
}

constexpr std::pair<const char*, BrushShapeKind> kShapes[] = {
    {"sphere", BrushShapeKind::sphere}, {"cylinder", BrushShapeKind::cylinder}, {"cone", BrushShapeKind::cone}};
constexpr std::pair<const char*, FilterKind> kFilters[] = {
    {"over", FilterKind::over}, {"blend", FilterKind::blend}, {"distance", FilterKind::distance}};
constexpr std::pair<const char*, Falloff> kFalloffs[] = {
    {"linear", Falloff::linear}, {"smooth", Falloff::smooth}, {"proportional", Falloff::proportional}};
constexpr std::pair<const char*, Fill> kFills[] = {{"flood", Fill::flood}, {"volume", Fill::volume}};
constexpr std::pair<const char*, Occlusion> kOcclusions[] = {
    {"facing", Occlusion::facing}, {"visible", Occlusion::visible}, {"none", Occlusion::none}};

template <class Enum, std::size_t N>
const char* name_of(Enum e, const std::pair<const char*, Enum> (&options)[N]) {
  for (const auto& [text, value] : options)
    if (value == e) return text;
  return "?";
}

constexpr std::pair<const char*, int> kDirections[] = {{"pull", 1}, {"push", -1}};

Displacement parse_displace(const json& value, const std::filesystem::path& name) {
  if (!value.is_object())
    bad_key(name, "displace", "must be an object {\"amount\", \"direction\", \"max_edge_length\"}, got " + value.dump());
  Displacement d;
  std::optional<float> amount, max_edge;
  for (const auto& [key, item] : value.items()) {
    const std::string path = "displace." + key;
    if (key == "amount") {
      amount = positive(item, name, path);
    } else if (key == "direction") {
      d.sign = choice(item, name, path, kDirections);
    } else if (key == "max_edge_length") {
      max_edge = positive(item, name, path);
    } else {
      bad_key(name, path, "unknown key (known: amount, direction, max_edge_length)");
    }
  }
  if (!amount) bad_key(name, "displace.amount", "is required");
  if (!max_edge) bad_key(name, "displace.max_edge_length", "is required");
  d.amount = *amount;
  d.max_edge_length = *max_edge;
  return d;
}

constexpr std::pair<const char*, float> kPressureCurves[] = {{"linear", 1.0f}, {"soft", 0.5f}, {"firm", 2.0f}};

PressureRange pressure_range(const json& value, const std::filesystem::path& name, const std::string& key, float lo,
                             float hi, bool open_low) {
  if (!value.is_array() || value.size() != 2) bad_key(name, key, "must be [min, max], got " + value.dump());
  PressureRange r;
  r.min = number(value[0], name, key);
  r.max = number(value[1], name, key);
  for (const float f : {r.min, r.max}) {
    if (!(open_low ? f > lo : f >= lo) || !(f <= hi)) {
      bad_key(name, key,
              std::string("values must be in ") + (open_low ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
                  "], got " + value.dump());
    }
  }
  return r;
}

Pressure parse_pressure(const json& value, const std::filesystem::path& name) {
  if (!value.is_object())
    bad_key(name, "pressure", "must be an object {\"radius\": [min, max], \"alpha\": [min, max], \"curve\"}, got " +
                                  value.dump());
  Pressure p;
  bool curve = false, gamma = false;
  for (const auto& [key, item] : value.items()) {
    const std::string path = "pressure." + key;
    if (key == "radius") {
      p.radius = pressure_range(item, name, path, 0.0f, 16.0f, true);
    } else if (key == "alpha") {
      p.alpha = pressure_range(item, name, path, 0.0f, 1.0f, false);
    } else if (key == "curve") {
      p.gamma = choice(item, name, path, kPressureCurves);
      curve = true;
    } else if (key == "gamma") {
      p.gamma = positive(item, name, path);
      if (p.gamma > 100.0f) bad_key(name, path, "must be at most 100, got " + item.dump());
      gamma = true;
    } else {
      bad_key(name, path, "unknown key (known: radius, alpha, curve, gamma)");
    }
  }
  if (curve && gamma) bad_key(name, "pressure", "takes \"curve\" or \"gamma\", not both");
  if (!p.radius && !p.alpha) bad_key(name, "pressure", "needs \"radius\" or \"alpha\" (or both)");
  return p;
}

Rgba8 rgba(const json& value, const std::filesystem::path& name, const std::string& key) {
  if (!value.is_array() || (value.size() != 3 && value.size() != 4))
    bad_key(name, key, "must be [r, g, b] or [r, g, b, a], got " + value.dump());
  std::uint8_t c[4] = {0, 0, 0, 255};
  for (std::size_t i = 0; i < value.size(); ++i) {
    const json& component = value[i];
    if (!component.is_number_integer() || component.get<std::int64_t>() < 0 || component.get<std::int64_t>() > 255)
      bad_key(name, key, "components must be integers 0-255, got " + component.dump());
    c[i] = static_cast<std::uint8_t>(component.get<std::int64_t>());
  }
  return {c[0], c[1], c[2], c[3]};
}

template <int N>
Eigen::Matrix<float, N, 1> vector_of(const json& value, const std::filesystem::path& name, const std::string& key) {
  if (!value.is_array() || value.size() != N)
    bad_key(name, key, "must be an array of " + std::to_string(N) + " numbers, got " + value.dump());
  Eigen::Matrix<float, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = number(value[static_cast<std::size_t>(i)], name, key);
  return v;
}

constexpr std::pair<const char*, SolidPattern> kPatterns[] = {{"checker", SolidPattern::checker},
                                                              {"noise", SolidPattern::value_noise},
                                                              {"perlin", SolidPattern::perlin},
                                                              {"marble", SolidPattern::marble}};
constexpr std::pair<const char*, TextureWrap> kWraps[] = {{"clamp", TextureWrap::clamp}, {"tile", TextureWrap::tile}};
constexpr std::pair<const char*, int> kTextureKinds[] = {{"checker", 0}, {"noise", 0},  {"perlin", 0},
                                                         {"marble", 0},  {"volume", 1}, {"image", 2}};

// Refuses keys of `object` (at key path `key`, e.g. "texture.plane") that are not in `known`.
void check_keys(const json& object, const std::filesystem::path& name, const std::string& key,
                std::initializer_list<const char*> known) {
  if (!object.is_object()) bad_key(name, key, "must be an object, got " + object.dump());
  for (const auto& [k, v] : object.items()) {
    bool ok = false;
    std::string list;
    for (const char* known_key : known) {
      ok = ok || k == known_key;
      list += (list.empty() ? "" : ", ") + std::string(known_key);
    }
    if (!ok) bad_key(name, key + "." + k, "unknown key here (known: " + list + ")");
  }
}

const json& required(const json& object, const char* k, const std::filesystem::path& name, const std::string& key) {
  const auto it = object.find(k);
  if (it == object.end()) bad_key(name, key + "." + k, "is required here");
  return *it;
}

std::filesystem::path texture_path(const json& object, const std::filesystem::path& name, const std::string& key) {
  const json& value = required(object, "path", name, key);
  if (!value.is_string() || value.get_ref<const std::string&>().empty())
    bad_key(name, key + ".path", "must be a non-empty string, got " + value.dump());
  std::filesystem::path path = value.get<std::string>();
  // Relative to the brush file's directory, not the working directory; held absolute, so that the brush can
  // be written anywhere and still name the same file.
  if (path.is_relative()) path = name.parent_path() / path;
  std::error_code error;
  path = std::filesystem::absolute(path, error).lexically_normal();
  // Devices and pipes could block or never end: only regular files are textures.
  if (error || !std::filesystem::is_regular_file(path, error))
    bad_key(name, key + ".path", "\"" + path.string() + "\" is not a readable regular file");
  return path;
}

Eigen::Quaternionf plane_rotation(const json& plane, const std::filesystem::path& name, const std::string& key) {
  const bool has_rotation = plane.contains("rotation"), has_normal = plane.contains("normal");
  if (has_rotation && (has_normal || plane.contains("up")))
    bad_key(name, key + ".rotation", "give either rotation or normal (and up), not both");
  if (has_rotation) {
    const Eigen::Vector4f q = vector_of<4>(plane["rotation"], name, key + ".rotation");
    if (!(q.norm() > 1e-6f && std::isfinite(q.norm())))
      bad_key(name, key + ".rotation", "must be a non-zero quaternion [w, x, y, z]");
    return Eigen::Quaternionf(q[0], q[1], q[2], q[3]);  // kept as given: written back bit for bit
  }
  if (!has_normal) {
    if (plane.contains("up")) bad_key(name, key + ".up", "needs a normal");
    return Eigen::Quaternionf::Identity();
  }
  const Vec3f normal = vector_of<3>(plane["normal"], name, key + ".normal");
  if (!(normal.norm() > 1e-6f && std::isfinite(normal.norm())))
    bad_key(name, key + ".normal", "must be a non-zero vector of finite length");
  const Vec3f z = normal.normalized();
  if (!plane.contains("up")) return Eigen::Quaternionf::FromTwoVectors(Vec3f::UnitZ(), z);
  const Vec3f up = vector_of<3>(plane["up"], name, key + ".up");
  const Vec3f y_raw = up - z * z.dot(up);
  if (!(y_raw.norm() > 1e-6f * up.norm() && std::isfinite(up.norm())))
    bad_key(name, key + ".up", "must not be parallel to the normal, got " + plane["up"].dump());
  Eigen::Matrix3f frame;
  frame.col(1) = y_raw.normalized();
  frame.col(2) = z;
  frame.col(0) = frame.col(1).cross(z);
  return Eigen::Quaternionf(frame);
}

std::shared_ptr<const ColorSource> parse_texture(const json& t, const std::filesystem::path& name) {
  const std::string key = "texture";
  if (!t.is_object()) bad_key(name, key, "must be an object with a \"kind\", got " + t.dump());
  const int family = choice(required(t, "kind", name, key), name, key + ".kind", kTextureKinds);
  const std::string kind = t["kind"].get<std::string>();
  if (family == 0) {
    check_keys(t, name, key, {"kind", "scale", "offset", "colors", "seed"});
    SolidTextureOptions o;
    o.pattern = choice(t["kind"], name, key + ".kind", kPatterns);
    o.scale = positive(required(t, "scale", name, key), name, key + ".scale");
    if (t.contains("offset")) o.offset = vector_of<3>(t["offset"], name, key + ".offset");
    if (t.contains("colors")) {
      const json& colors = t["colors"];
      if (!colors.is_array() || colors.size() != 2)
        bad_key(name, key + ".colors", "must be two colours [[r, g, b, a], [r, g, b, a]], got " + colors.dump());
      for (std::size_t i = 0; i < 2; ++i) o.colors[i] = rgba(colors[i], name, key + ".colors");
    }
    if (t.contains("seed")) {
      const json& seed = t["seed"];
      if (!seed.is_number_integer() || seed.get<std::int64_t>() < 0 || seed.get<std::int64_t>() > 0xffffffffll)
        bad_key(name, key + ".seed", "must be an integer 0 to 4294967295, got " + seed.dump());
      o.seed = static_cast<std::uint32_t>(seed.get<std::int64_t>());
    }
    return std::make_shared<SolidTexture>(o);
  }
  if (family == 1) {
    check_keys(t, name, key, {"kind", "path", "scale", "offset", "wrap"});
    VolumeTextureOptions o;
    o.path = texture_path(t, name, key);
    o.scale = positive(required(t, "scale", name, key), name, key + ".scale");
    if (t.contains("offset")) o.offset = vector_of<3>(t["offset"], name, key + ".offset");
    if (t.contains("wrap")) o.wrap = choice(t["wrap"], name, key + ".wrap", kWraps);
    std::shared_ptr<const io::RgbaVolume> volume;
    try {
      volume = std::make_shared<const io::RgbaVolume>(io::read_volume_file(o.path));
    } catch (const IoError& e) {
      bad_key(name, key + ".path", e.what());
    }
    return std::make_shared<VolumeTexture>(std::move(volume), o);
  }
  check_keys(t, name, key, {"kind", "path", "plane", "wrap"});
  ImageTextureOptions o;
  o.path = texture_path(t, name, key);
  if (t.contains("wrap")) o.wrap = choice(t["wrap"], name, key + ".wrap", kWraps);
  const std::string plane_key = key + ".plane";
  const json& plane = required(t, "plane", name, key);
  check_keys(plane, name, plane_key, {"origin", "rotation", "normal", "up", "width", "height"});
  if (plane.contains("origin")) o.plane.origin = vector_of<3>(plane["origin"], name, plane_key + ".origin");
  o.plane.rotation = plane_rotation(plane, name, plane_key);
  o.plane.width = positive(required(plane, "width", name, plane_key), name, plane_key + ".width");
  o.plane.height = positive(required(plane, "height", name, plane_key), name, plane_key + ".height");
  std::shared_ptr<const io::ImageRgba8> image;
  try {
    image = std::make_shared<const io::ImageRgba8>(io::read_image_file(o.path));
  } catch (const IoError& e) {
    bad_key(name, key + ".path", e.what());
  }
  return std::make_shared<ImageTexture>(std::move(image), o);
}

constexpr const char* kChannelNames[] = {"color", "specular", "shininess"};

Channels parse_channels(const json& value, const std::filesystem::path& name) {
  const std::string key = "channel";
  const std::string expected = "must be \"color\", \"specular\", \"shininess\" or a non-empty array of them";
  if (!value.is_string() && !(value.is_array() && !value.empty()))
    bad_key(name, key, expected + ", got " + value.dump());
  Channels channels{false, false, false};
  const auto add = [&](const json& item) {
    bool* slots[] = {&channels.color, &channels.specular, &channels.shininess};
    if (item.is_string())
      for (int i = 0; i < 3; ++i)
        if (item.get_ref<const std::string&>() == kChannelNames[i]) {
          if (*slots[i]) bad_key(name, key, "names " + item.dump() + " twice");
          *slots[i] = true;
          return;
        }
    bad_key(name, key, expected + ", got " + item.dump());
  };
  if (value.is_string()) {
    add(value);
  } else {
    for (const json& item : value) add(item);
  }
  return channels;
}

template <class Json>
Json vector_json(const auto& v) {
  Json a = Json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

std::string written_path(const std::filesystem::path& path, const std::filesystem::path& base_dir) {
  if (path.empty()) throw InvalidInput("brush_to_json: the brush's texture has no file path");
  if (!base_dir.empty()) {
    std::error_code error;
    const std::filesystem::path relative =
        std::filesystem::absolute(path, error).lexically_relative(std::filesystem::absolute(base_dir, error));
    if (!relative.empty()) return relative.string();
  }
  return path.string();
}

nlohmann::ordered_json texture_json(const ColorSource& source, const std::filesystem::path& base_dir) {
  using ojson = nlohmann::ordered_json;
  ojson j;
  if (const auto* solid = dynamic_cast<const SolidTexture*>(&source)) {
    const SolidTextureOptions& o = solid->options();
    j["kind"] = name_of(o.pattern, kPatterns);
    j["scale"] = o.scale;
    j["offset"] = vector_json<ojson>(o.offset);
    const auto color = [](Rgba8 c) { return ojson::array({c.r, c.g, c.b, c.a}); };
    j["colors"] = ojson::array({color(o.colors[0]), color(o.colors[1])});
    j["seed"] = o.seed;
  } else if (const auto* volume = dynamic_cast<const VolumeTexture*>(&source)) {
    const VolumeTextureOptions& o = volume->options();
    j["kind"] = "volume";
    j["path"] = written_path(o.path, base_dir);
    j["scale"] = o.scale;
    j["offset"] = vector_json<ojson>(o.offset);
    j["wrap"] = name_of(o.wrap, kWraps);
  } else if (const auto* image = dynamic_cast<const ImageTexture*>(&source)) {
    const ImageTextureOptions& o = image->options();
    const Eigen::Quaternionf& q = o.plane.rotation;
    j["kind"] = "image";
    j["path"] = written_path(o.path, base_dir);
    j["plane"] = {{"origin", vector_json<ojson>(o.plane.origin)},
                  {"rotation", ojson::array({q.w(), q.x(), q.y(), q.z()})},
                  {"width", o.plane.width},
                  {"height", o.plane.height}};
    j["wrap"] = name_of(o.wrap, kWraps);
  } else {
    throw InvalidInput("brush_to_json: this colour source has no BRUSH.json form");
  }
  return j;
}

std::uint64_t line_of(std::string_view text, std::size_t byte) {
  byte = std::min(byte, text.size());
  std::uint64_t line = 1;
  for (std::size_t i = 0; i < byte; ++i)
    if (text[i] == '\n') ++line;
  return line;
}

}  // namespace

Brush parse_brush_json(std::string_view text, const std::filesystem::path& name, float reference_length) {
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    // nlohmann reports the byte just past the problem (1-based).
    const std::size_t byte = e.byte > 0 ? e.byte - 1 : 0;
    throw IoError(name, std::string("malformed JSON: ") + e.what(), FileLocation{line_of(text, byte), byte});
  } catch (const json::exception& e) {  // not a parse_error: e.g. a number too large for a double (fuzzer find)
    throw IoError(name, std::string("malformed JSON: ") + e.what());
  }
  if (!root.is_object())
    throw IoError(name, "a brush file must hold one JSON object, got " + std::string(root.type_name()));

  Brush brush;
  std::optional<float> radius, length, height;
  Rgba8 color{255, 0, 0, 255};
  bool has_color = false;
  std::shared_ptr<const ColorSource> texture;
  brush.filter.alpha = 0.5f;
  for (const auto& [key, value] : root.items()) {
    if (key == "shape") {
      brush.shape.kind = choice(value, name, key, kShapes);
    } else if (key == "radius") {
      radius = positive(value, name, key);
    } else if (key == "length") {
      length = positive(value, name, key);
    } else if (key == "height") {
      height = positive(value, name, key);
    } else if (key == "angle_deg") {
      const float a = number(value, name, key);
      if (!(a > 0.0f && a < 90.0f))
        bad_key(name, key, "must be between 0 and 90 degrees (exclusive), got " + value.dump());
      brush.shape.angle_deg = a;
    } else if (key == "color") {
      color = rgba(value, name, key);
      has_color = true;
    } else if (key == "texture") {
      texture = parse_texture(value, name);
    } else if (key == "channel") {
      brush.channels = parse_channels(value, name);
    } else if (key == "filter") {
      brush.filter.kind = choice(value, name, key, kFilters);
    } else if (key == "alpha") {
      const float a = number(value, name, key);
      if (!(a >= 0.0f && a <= 1.0f)) bad_key(name, key, "must be in [0, 1], got " + value.dump());
      brush.filter.alpha = a;
    } else if (key == "falloff") {
      brush.filter.falloff = choice(value, name, key, kFalloffs);
    } else if (key == "fill") {
      brush.fill = choice(value, name, key, kFills);
    } else if (key == "occlusion") {
      brush.occlusion = choice(value, name, key, kOcclusions);
    } else if (key == "displace") {
      brush.displace = parse_displace(value, name);
    } else if (key == "pressure") {
      brush.pressure = parse_pressure(value, name);
    } else if (key == "refine") {
      if (!value.is_boolean()) bad_key(name, key, "must be true or false, got " + value.dump());
      brush.refine = value.get<bool>();
    } else if (key == "glue") {
      if (!value.is_boolean()) bad_key(name, key, "must be true or false, got " + value.dump());
      brush.glue = value.get<bool>();
    } else {
      bad_key(name, key,
              "unknown key (known: shape, radius, length, angle_deg, height, color, texture, channel, filter, "
              "alpha, falloff, fill, occlusion, glue, displace, refine, pressure)");
    }
  }
  const bool needs_default = !radius || (!length && brush.shape.kind == BrushShapeKind::cylinder) ||
                             (!height && brush.shape.kind == BrushShapeKind::cone);
  if (needs_default && !(reference_length > 0.0f && std::isfinite(reference_length)))
    throw InvalidInput(name.string() + ": brush sizes left out need a positive reference length, got " +
                       std::to_string(reference_length));
  brush.shape.radius = radius ? *radius : reference_length / 50.0f;
  brush.shape.length = length ? *length : 2.0f * brush.shape.radius;
  brush.shape.height = height ? *height : 3.0f * brush.shape.radius;
  if (texture && has_color) bad_key(name, "color", "give either color or texture, not both");
  brush.source = texture ? texture : std::make_shared<SolidColor>(color);
  return brush;
}

Brush read_brush_file(const std::filesystem::path& path, float reference_length) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw IoError(path, std::string("cannot read: ") + std::strerror(errno));
  return parse_brush_json(buffer.str(), path, reference_length);
}

std::string brush_to_json(const Brush& brush, const std::filesystem::path& base_dir) {
  if (!brush.source) throw InvalidInput("brush_to_json: the brush has no colour source");
  if (!brush.channels.any()) throw InvalidInput("brush_to_json: the brush paints no channel");
  nlohmann::ordered_json j;
  j["shape"] = name_of(brush.shape.kind, kShapes);
  j["radius"] = brush.shape.radius;
  j["length"] = brush.shape.length;
  j["angle_deg"] = brush.shape.angle_deg;
  j["height"] = brush.shape.height;
  if (const auto* solid = dynamic_cast<const SolidColor*>(brush.source.get())) {
    const Rgba8 c = solid->color();
    j["color"] = {c.r, c.g, c.b, c.a};
  } else {
    j["texture"] = texture_json(*brush.source, base_dir);
  }
  const bool flags[] = {brush.channels.color, brush.channels.specular, brush.channels.shininess};
  nlohmann::ordered_json channels = nlohmann::ordered_json::array();
  for (int i = 0; i < 3; ++i)
    if (flags[i]) channels.push_back(kChannelNames[i]);
  j["channel"] = channels.size() == 1 ? channels[0] : channels;
  j["filter"] = name_of(brush.filter.kind, kFilters);
  j["alpha"] = brush.filter.alpha;
  j["falloff"] = name_of(brush.filter.falloff, kFalloffs);
  j["fill"] = name_of(brush.fill, kFills);
  j["occlusion"] = name_of(brush.occlusion, kOcclusions);
  j["glue"] = brush.glue;
  if (const auto& d = brush.displace) {
    nlohmann::ordered_json displace;
    displace["amount"] = d->amount;
    displace["direction"] = d->sign < 0 ? "push" : "pull";
    displace["max_edge_length"] = d->max_edge_length;
    j["displace"] = displace;
  }
  j["refine"] = brush.refine;
  if (const auto& p = brush.pressure) {
    nlohmann::ordered_json pressure;
    if (p->radius) pressure["radius"] = {p->radius->min, p->radius->max};
    if (p->alpha) pressure["alpha"] = {p->alpha->min, p->alpha->max};
    pressure["gamma"] = p->gamma;
    j["pressure"] = pressure;
  }
  return j.dump(2) + "\n";
}

}  // namespace scanpaint::paint
