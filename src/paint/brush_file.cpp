#include "paint/brush_file.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "core/errors.h"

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
      if (!value.is_array() || (value.size() != 3 && value.size() != 4))
        bad_key(name, key, "must be [r, g, b] or [r, g, b, a], got " + value.dump());
      std::uint8_t c[4] = {0, 0, 0, 255};
      for (std::size_t i = 0; i < value.size(); ++i) {
        const json& component = value[i];
        if (!component.is_number_integer() || component.get<std::int64_t>() < 0 || component.get<std::int64_t>() > 255)
          bad_key(name, key, "components must be integers 0-255, got " + component.dump());
        c[i] = static_cast<std::uint8_t>(component.get<std::int64_t>());
      }
      color = {c[0], c[1], c[2], c[3]};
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
    } else if (key == "refine") {
      if (!value.is_boolean()) bad_key(name, key, "must be true or false, got " + value.dump());
      brush.refine = value.get<bool>();
    } else if (key == "glue") {
      if (!value.is_boolean()) bad_key(name, key, "must be true or false, got " + value.dump());
      brush.glue = value.get<bool>();
    } else {
      bad_key(name, key,
              "unknown key (known: shape, radius, length, angle_deg, height, color, filter, alpha, "
              "falloff, fill, occlusion, glue, displace, refine)");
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
  brush.source = std::make_shared<SolidColor>(color);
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

std::string brush_to_json(const Brush& brush) {
  const auto* solid = dynamic_cast<const SolidColor*>(brush.source.get());
  if (!solid) throw InvalidInput("brush_to_json: only a solid colour source has a BRUSH.json form");
  if (!(brush.channels == Channels{})) throw InvalidInput("brush_to_json: BRUSH.json paints the colour channel only");
  const Rgba8 c = solid->color();
  nlohmann::ordered_json j;
  j["shape"] = name_of(brush.shape.kind, kShapes);
  j["radius"] = brush.shape.radius;
  j["length"] = brush.shape.length;
  j["angle_deg"] = brush.shape.angle_deg;
  j["height"] = brush.shape.height;
  j["color"] = {c.r, c.g, c.b, c.a};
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
  return j.dump(2) + "\n";
}

}  // namespace scanpaint::paint
