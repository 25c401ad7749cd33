// PLY reader and writer. The reader parses straight from the file's bytes: first the header into a small
// description, then each element in file order. Binary vertex records of fixed size and face lists that are
// all triangles take a parallel fast path; everything else, and any anomaly the fast path sees, goes through
// a sequential walker that is also what reports the exact line or byte of an error.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <string>
#include <string_view>
#include <vector>

#include <sys/mman.h>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "io/formats.h"
#include "io/texture_files.h"

namespace scanpaint::io {
namespace {

constexpr bool kHostLittleEndian = std::endian::native == std::endian::little;
constexpr std::uint64_t kMaxVertices = std::numeric_limits<std::uint32_t>::max();
// Records decoded per parallel batch; progress is reported between batches, from the calling thread.
constexpr std::size_t kBatchRecords = std::size_t{1} << 20;
constexpr std::size_t kGrainRecords = std::size_t{1} << 14;

FileLocation at_line(std::uint64_t line) {
  FileLocation where;
  where.line = line;
  return where;
}

FileLocation at_byte(std::uint64_t offset) {
  FileLocation where;
  where.byte_offset = offset;
  return where;
}

// Scalar types.

enum class Scalar : std::uint8_t { i8, u8, i16, u16, i32, u32, f32, f64 };

constexpr std::size_t scalar_size(Scalar type) {
  switch (type) {
    case Scalar::i8:
    case Scalar::u8: return 1;
    case Scalar::i16:
    case Scalar::u16: return 2;
    case Scalar::i32:
    case Scalar::u32:
    case Scalar::f32: return 4;
    case Scalar::f64: return 8;
  }
  return 0;
}

constexpr bool is_integer(Scalar type) { return type != Scalar::f32 && type != Scalar::f64; }

std::optional<Scalar> parse_scalar(std::string_view name) {
  if (name == "char" || name == "int8") return Scalar::i8;
  if (name == "uchar" || name == "uint8") return Scalar::u8;
  if (name == "short" || name == "int16") return Scalar::i16;
  if (name == "ushort" || name == "uint16") return Scalar::u16;
  if (name == "int" || name == "int32") return Scalar::i32;
  if (name == "uint" || name == "uint32") return Scalar::u32;
  if (name == "float" || name == "float32") return Scalar::f32;
  if (name == "double" || name == "float64") return Scalar::f64;
  return std::nullopt;
}

std::string_view scalar_name(Scalar type) {
  switch (type) {
    case Scalar::i8: return "char";
    case Scalar::u8: return "uchar";
    case Scalar::i16: return "short";
    case Scalar::u16: return "ushort";
    case Scalar::i32: return "int";
    case Scalar::u32: return "uint";
    case Scalar::f32: return "float";
    case Scalar::f64: return "double";
  }
  return "?";
}

// Value limits of the integer types, for range checks of ascii values.
std::int64_t scalar_min(Scalar type) {
  switch (type) {
    case Scalar::i8: return std::numeric_limits<std::int8_t>::min();
    case Scalar::i16: return std::numeric_limits<std::int16_t>::min();
    case Scalar::i32: return std::numeric_limits<std::int32_t>::min();
    default: return 0;
  }
}

std::int64_t scalar_max(Scalar type) {
  switch (type) {
    case Scalar::i8: return std::numeric_limits<std::int8_t>::max();
    case Scalar::u8: return std::numeric_limits<std::uint8_t>::max();
    case Scalar::i16: return std::numeric_limits<std::int16_t>::max();
    case Scalar::u16: return std::numeric_limits<std::uint16_t>::max();
    case Scalar::i32: return std::numeric_limits<std::int32_t>::max();
    default: return std::numeric_limits<std::uint32_t>::max();
  }
}

template <class T, bool Swap>
T load(const char* p) {
  if constexpr (sizeof(T) == 1) {
    T value;
    std::memcpy(&value, p, 1);
    return value;
  } else {
    using Bits = std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                    std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;
    Bits bits;
    std::memcpy(&bits, p, sizeof bits);
    if constexpr (Swap) {
      if constexpr (sizeof(T) == 2) bits = __builtin_bswap16(bits);
      if constexpr (sizeof(T) == 4) bits = __builtin_bswap32(bits);
      if constexpr (sizeof(T) == 8) bits = __builtin_bswap64(bits);
    }
    return std::bit_cast<T>(bits);
  }
}

template <bool Swap>
double load_real(const char* p, Scalar type) {
  switch (type) {
    case Scalar::i8: return load<std::int8_t, Swap>(p);
    case Scalar::u8: return load<std::uint8_t, Swap>(p);
    case Scalar::i16: return load<std::int16_t, Swap>(p);
    case Scalar::u16: return load<std::uint16_t, Swap>(p);
    case Scalar::i32: return load<std::int32_t, Swap>(p);
    case Scalar::u32: return load<std::uint32_t, Swap>(p);
    case Scalar::f32: return load<float, Swap>(p);
    case Scalar::f64: return load<double, Swap>(p);
  }
  return 0.0;
}

// Integer types only (the header check guarantees list counts and indices are integers).
template <bool Swap>
std::int64_t load_integer(const char* p, Scalar type) {
  switch (type) {
    case Scalar::i8: return load<std::int8_t, Swap>(p);
    case Scalar::u8: return load<std::uint8_t, Swap>(p);
    case Scalar::i16: return load<std::int16_t, Swap>(p);
    case Scalar::u16: return load<std::uint16_t, Swap>(p);
    case Scalar::i32: return load<std::int32_t, Swap>(p);
    case Scalar::u32: return load<std::uint32_t, Swap>(p);
    default: return 0;
  }
}

// Header.

enum class Encoding { ascii, binary_little_endian, binary_big_endian };

struct Property {
  std::string name;
  Scalar type = Scalar::f32;  // the item type of a list
  bool is_list = false;
  Scalar count_type = Scalar::u8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  std::uint64_t header_line = 0;

  int find(std::string_view property_name) const {
    for (std::size_t i = 0; i < properties.size(); ++i)
      if (properties[i].name == property_name) return static_cast<int>(i);
    return -1;
  }
  bool fixed_size() const {
    return std::none_of(properties.begin(), properties.end(), [](const Property& p) { return p.is_list; });
  }
  //! Bytes of a binary record with every list empty: the exact size when fixed_size().
  std::size_t min_record_bytes() const {
    std::size_t bytes = 0;
    for (const Property& p : properties) bytes += scalar_size(p.is_list ? p.count_type : p.type);
    return bytes;
  }
};

struct Header {
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  LengthUnit units = LengthUnit::unknown;
  //! `comment TextureFile NAME` lines (MeshLab's convention), in order: texture i of the face's texnumber.
  std::vector<std::string> texture_files;
  std::size_t data_offset = 0;
  std::uint64_t end_header_line = 0;
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

Header parse_header(std::span<const char> bytes, const std::filesystem::path& name) {
  const std::string_view text(bytes.data(), bytes.size());
  if (!(text.starts_with("ply\n") || text.starts_with("ply\r\n") || text == "ply"))
    throw IoError(name, "not a PLY file (it does not start with the line 'ply')", at_line(1));

  Header header;
  bool have_format = false;
  std::size_t pos = 0;
  std::uint64_t line_number = 0;
  while (pos < text.size()) {
    const std::size_t newline = text.find('\n', pos);
    const std::size_t line_end = newline == std::string_view::npos ? text.size() : newline;
    std::string_view line = text.substr(pos, line_end - pos);
    pos = newline == std::string_view::npos ? text.size() : newline + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_number == 1) continue;  // "ply", checked above

    const auto bad = [&](const std::string& message) { return IoError(name, message, at_line(line_number)); };
    const std::vector<std::string_view> words = split_words(line);
    if (words.empty()) continue;
    const std::string_view keyword = words[0];

    if (keyword == "comment" || keyword == "obj_info") {
      // Free text; only "comment units <u>" carries meaning, and an unknown unit leaves the units unknown
      // rather than refusing a file over a comment.
      if (keyword == "comment" && words.size() >= 3 && words[1] == "TextureFile") {
        // The name is the rest of the line: it may hold spaces.
        const std::size_t at = line.find("TextureFile") + std::string_view("TextureFile").size();
        std::string_view file = line.substr(at);
        while (!file.empty() && (file.front() == ' ' || file.front() == '\t')) file.remove_prefix(1);
        while (!file.empty() && (file.back() == ' ' || file.back() == '\t')) file.remove_suffix(1);
        header.texture_files.emplace_back(file);
      } else if (keyword == "comment" && words.size() == 3 && words[1] == "units") {
        try {
          header.units = parse_length_unit(words[2]);
        } catch (const InvalidInput&) {
          header.units = LengthUnit::unknown;
        }
      }
    } else if (keyword == "format") {
      if (have_format) throw bad("bad header: a second 'format' line");
      if (words.size() != 3) throw bad("bad header: expected 'format <encoding> 1.0'");
      if (words[1] == "ascii")
        header.encoding = Encoding::ascii;
      else if (words[1] == "binary_little_endian")
        header.encoding = Encoding::binary_little_endian;
      else if (words[1] == "binary_big_endian")
        header.encoding = Encoding::binary_big_endian;
      else
        throw bad("unknown PLY format '" + std::string(words[1]) + "'");
      if (words[2] != "1.0" && words[2] != "1") throw bad("unsupported PLY version '" + std::string(words[2]) + "'");
      have_format = true;
    } else if (keyword == "element") {
      if (words.size() != 3) throw bad("bad header: expected 'element <name> <count>'");
      Element element;
      element.name = std::string(words[1]);
      const std::string_view count = words[2];
      const auto [end, ec] = std::from_chars(count.data(), count.data() + count.size(), element.count);
      if (ec != std::errc() || end != count.data() + count.size())
        throw bad("bad element count '" + std::string(count) + "' for element '" + element.name + "'");
      for (const Element& other : header.elements)
        if (other.name == element.name) throw bad("bad header: element '" + element.name + "' declared twice");
      element.header_line = line_number;
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) throw bad("bad header: 'property' before any 'element'");
      Element& element = header.elements.back();
      Property property;
      if (words.size() >= 2 && words[1] == "list") {
        if (words.size() != 5) throw bad("bad header: expected 'property list <count type> <item type> <name>'");
        const auto count_type = parse_scalar(words[2]);
        const auto item_type = parse_scalar(words[3]);
        if (!count_type) throw bad("unsupported property type '" + std::string(words[2]) + "'");
        if (!item_type) throw bad("unsupported property type '" + std::string(words[3]) + "'");
        if (!is_integer(*count_type))
          throw bad("list count type '" + std::string(words[2]) + "' is not an integer type");
        property.is_list = true;
        property.count_type = *count_type;
        property.type = *item_type;
        property.name = std::string(words[4]);
      } else {
        if (words.size() != 3) throw bad("bad header: expected 'property <type> <name>'");
        const auto type = parse_scalar(words[1]);
        if (!type) throw bad("unsupported property type '" + std::string(words[1]) + "'");
        property.type = *type;
        property.name = std::string(words[2]);
      }
      if (element.find(property.name) >= 0)
        throw bad("bad header: property '" + property.name + "' declared twice in element '" + element.name + "'");
      element.properties.push_back(std::move(property));
    } else if (keyword == "end_header") {
      if (words.size() != 1) throw bad("bad header: unexpected text after 'end_header'");
      if (!have_format) throw bad("bad header: no 'format' line");
      header.data_offset = pos;
      header.end_header_line = line_number;
      return header;
    } else {
      throw bad("bad header: unexpected line '" + std::string(line.substr(0, 80)) + "'");
    }
  }
  throw IoError(name, "bad header: no 'end_header' line", at_line(line_number));
}

// What the mesh takes from each element.

enum class Role : std::uint8_t {
  none, x, y, z, nx, ny, nz, red, green, blue, alpha, specular, shininess, tu, tv, count
};

Role role_from_name(std::string_view name) {
  if (name == "x") return Role::x;
  if (name == "y") return Role::y;
  if (name == "z") return Role::z;
  if (name == "nx") return Role::nx;
  if (name == "ny") return Role::ny;
  if (name == "nz") return Role::nz;
  if (name == "red" || name == "diffuse_red") return Role::red;
  if (name == "green" || name == "diffuse_green") return Role::green;
  if (name == "blue" || name == "diffuse_blue") return Role::blue;
  if (name == "alpha" || name == "diffuse_alpha") return Role::alpha;
  if (name == "specular") return Role::specular;
  if (name == "shininess") return Role::shininess;
  if (name == "texture_u" || name == "s" || name == "u") return Role::tu;
  if (name == "texture_v" || name == "t" || name == "v") return Role::tv;
  return Role::none;
}

struct Field {
  bool present = false;
  Scalar type = Scalar::f32;
  std::size_t offset = 0;  // within a fixed-size record
};

struct VertexPlan {
  std::vector<Role> roles;  // per property
  Field fields[static_cast<int>(Role::count)];
  bool normals = false, colors = false, materials = false;
  //! Per-vertex texture coordinates (texture_u/texture_v, s/t or u/v).
  bool uvs = false;
  //! A coordinate is a double: the values are kept in double until the global shift is known.
  bool double_positions = false;
  bool fixed = false;
  std::size_t stride = 0;
  // Fast-path layouts: three floats in a row, four (or three) uchars in a row.
  bool packed_positions = false, packed_normals = false, packed_rgba = false, packed_rgb = false;

  const Field& field(Role role) const { return fields[static_cast<int>(role)]; }
};

struct IndexListPlan {
  int property = -1;
  Scalar count_type = Scalar::u8;
  Scalar index_type = Scalar::i32;
  // For the all-triangles fast path: the record size when every list holds three indices, and where the
  // count and the indices sit in it. Only valid when every other property is a scalar.
  bool fixed_others = false;
  std::size_t triangle_stride = 0;
  std::size_t count_offset = 0;
  std::size_t indices_offset = 0;
  //! A face's `texcoord` list (u v per corner, MeshLab's convention) and `texnumber`, or -1.
  int texcoord = -1;
  int texnumber = -1;
};

// What faces carry beside their vertices: per-corner texture coordinates of the triangles (after the fan
// triangulation) and each triangle's texture number, filled only when the face element has them.
struct FaceAttributes {
  std::vector<Vec2f> corner_uvs;
  std::vector<bool> corner_uv_present;  // per triangle
  std::vector<std::int64_t> texnumbers;  // per triangle
  std::vector<std::int64_t> texnumber_records;  // per triangle: the face record, for messages
};

VertexPlan plan_vertices(const Element& element, const std::filesystem::path& name) {
  VertexPlan plan;
  plan.roles.resize(element.properties.size(), Role::none);
  for (std::size_t i = 0; i < element.properties.size(); ++i) {
    const Property& property = element.properties[i];
    const Role role = role_from_name(property.name);
    if (role == Role::none) continue;
    if (property.is_list) {
      if (role == Role::x || role == Role::y || role == Role::z)
        throw IoError(name, "vertex property '" + property.name + "' is a list, not a scalar",
                      at_line(element.header_line));
      continue;  // an unknown list that happens to share a name: skipped like any other
    }
    plan.roles[i] = role;
    plan.fields[static_cast<int>(role)].present = true;
    plan.fields[static_cast<int>(role)].type = property.type;
  }
  for (Role role : {Role::x, Role::y, Role::z})
    if (!plan.field(role).present)
      throw IoError(name, "vertex element has no scalar property 'x', 'y' and 'z'", at_line(element.header_line));
  const auto all_present = [&](std::initializer_list<Role> roles) {
    return std::all_of(roles.begin(), roles.end(), [&](Role r) { return plan.field(r).present; });
  };
  plan.normals = all_present({Role::nx, Role::ny, Role::nz});
  plan.colors = all_present({Role::red, Role::green, Role::blue});
  plan.materials = plan.field(Role::specular).present || plan.field(Role::shininess).present;
  plan.uvs = all_present({Role::tu, Role::tv});
  plan.double_positions = plan.field(Role::x).type == Scalar::f64 || plan.field(Role::y).type == Scalar::f64 ||
                          plan.field(Role::z).type == Scalar::f64;
  // A partial normal or colour set is not usable: treat those properties as unknown.
  for (std::size_t i = 0; i < plan.roles.size(); ++i) {
    const Role role = plan.roles[i];
    if (!plan.normals && (role == Role::nx || role == Role::ny || role == Role::nz)) plan.roles[i] = Role::none;
    if (!plan.colors && (role == Role::red || role == Role::green || role == Role::blue || role == Role::alpha))
      plan.roles[i] = Role::none;
    if (!plan.uvs && (role == Role::tu || role == Role::tv)) plan.roles[i] = Role::none;
  }

  plan.fixed = element.fixed_size();
  if (plan.fixed) {
    std::size_t offset = 0;
    for (std::size_t i = 0; i < element.properties.size(); ++i) {
      if (plan.roles[i] != Role::none) plan.fields[static_cast<int>(plan.roles[i])].offset = offset;
      offset += scalar_size(element.properties[i].type);
    }
    plan.stride = offset;
    const auto packed = [&](std::initializer_list<Role> roles, Scalar type) {
      std::size_t expected = plan.field(*roles.begin()).offset;
      for (Role r : roles) {
        const Field& f = plan.field(r);
        if (!f.present || f.type != type || f.offset != expected) return false;
        expected += scalar_size(type);
      }
      return true;
    };
    plan.packed_positions = packed({Role::x, Role::y, Role::z}, Scalar::f32);
    plan.packed_normals = plan.normals && packed({Role::nx, Role::ny, Role::nz}, Scalar::f32);
    plan.packed_rgba = plan.colors && packed({Role::red, Role::green, Role::blue, Role::alpha}, Scalar::u8);
    plan.packed_rgb = plan.colors && !plan.packed_rgba && !plan.field(Role::alpha).present &&
                      packed({Role::red, Role::green, Role::blue}, Scalar::u8);
  }
  return plan;
}

IndexListPlan plan_index_list(const Element& element, const std::filesystem::path& name) {
  IndexListPlan plan;
  plan.property = element.find("vertex_indices");
  if (plan.property < 0) plan.property = element.find("vertex_index");
  if (plan.property < 0)
    throw IoError(name, "element '" + element.name + "' has no 'vertex_indices' list", at_line(element.header_line));
  const Property& list = element.properties[static_cast<std::size_t>(plan.property)];
  if (!list.is_list)
    throw IoError(name, "'" + list.name + "' of element '" + element.name + "' is not a list",
                  at_line(element.header_line));
  if (!is_integer(list.type))
    throw IoError(name, "unsupported index type '" + std::string(scalar_name(list.type)) + "' for '" + list.name +
                            "' (indices must be integers)",
                  at_line(element.header_line));
  plan.count_type = list.count_type;
  plan.index_type = list.type;
  plan.texcoord = element.find("texcoord");
  if (plan.texcoord >= 0 && !element.properties[static_cast<std::size_t>(plan.texcoord)].is_list) plan.texcoord = -1;
  plan.texnumber = element.find("texnumber");
  if (plan.texnumber >= 0 && element.properties[static_cast<std::size_t>(plan.texnumber)].is_list) plan.texnumber = -1;
  plan.fixed_others = plan.texnumber < 0;
  std::size_t offset = 0;
  for (std::size_t i = 0; i < element.properties.size(); ++i) {
    const Property& p = element.properties[i];
    if (static_cast<int>(i) == plan.property) {
      plan.count_offset = offset;
      plan.indices_offset = offset + scalar_size(p.count_type);
      offset = plan.indices_offset + 3 * scalar_size(p.type);
    } else if (p.is_list) {
      plan.fixed_others = false;
    } else {
      offset += scalar_size(p.type);
    }
  }
  plan.triangle_stride = offset;
  return plan;
}

// Value conversions.

std::uint8_t unit_to_byte(double v) {
  if (!(v > 0.0)) return 0;  // also NaN
  if (v >= 1.0) return 255;
  return static_cast<std::uint8_t>(std::lround(v * 255.0));
}

std::uint8_t clamp_to_byte(double v) {
  if (!(v > 0.0)) return 0;
  if (v >= 255.0) return 255;
  return static_cast<std::uint8_t>(std::lround(v));
}

// Colours and specular strength: integers are 0-255, floats are 0-1. Shininess is an exponent either way.
std::uint8_t color_byte(double v, Scalar type) { return is_integer(type) ? clamp_to_byte(v) : unit_to_byte(v); }

bool finite_float(float v) { return (std::bit_cast<std::uint32_t>(v) & 0x7f800000u) != 0x7f800000u; }

std::string describe_float(double v) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

// Readers: the sequential walkers are written once against this interface.

class Context {
 public:
  void set(const Element* element, std::uint64_t record) {
    element_ = element;
    record_ = record;
  }
  std::string prefix() const {
    if (!element_) return {};
    return "element '" + element_->name + "' record " + std::to_string(record_) + ": ";
  }

 private:
  const Element* element_ = nullptr;
  std::uint64_t record_ = 0;
};

template <bool Swap>
class BinaryReader {
 public:
  BinaryReader(std::span<const char> bytes, std::size_t offset, const std::filesystem::path& name)
      : data_(bytes.data()), size_(bytes.size()), pos_(offset), name_(name) {}

  std::size_t offset() const { return pos_; }
  void seek(std::size_t offset) { pos_ = offset; }
  std::size_t remaining() const { return size_ - pos_; }
  const char* data() const { return data_; }
  std::size_t size() const { return size_; }
  Context& context() { return context_; }

  [[noreturn]] void fail(const std::string& message) const {
    throw IoError(name_, context_.prefix() + message, at_byte(value_offset_));
  }
  [[noreturn]] void fail_at(std::size_t offset, const std::string& message) const {
    throw IoError(name_, context_.prefix() + message, at_byte(offset));
  }
  //! At the last value read, by byte offset (the ascii reader adds its line).
  [[noreturn]] void fail_located(const std::string& message) const { fail(message); }

  double real(Scalar type) {
    const std::size_t bytes = scalar_size(type);
    need(bytes);
    value_offset_ = pos_;
    const double value = load_real<Swap>(data_ + pos_, type);
    pos_ += bytes;
    return value;
  }
  std::int64_t integer(Scalar type) {
    const std::size_t bytes = scalar_size(type);
    need(bytes);
    value_offset_ = pos_;
    const std::int64_t value = load_integer<Swap>(data_ + pos_, type);
    pos_ += bytes;
    return value;
  }
  void skip(Scalar type, std::uint64_t count = 1) {
    // count was checked against the remaining bytes by list_count, or is 1.
    const std::size_t bytes = static_cast<std::size_t>(count) * scalar_size(type);
    need(bytes);
    pos_ += bytes;
  }
  //! Reads a list count and refuses a negative one or one the rest of the file cannot hold.
  std::uint64_t list_count(Scalar count_type, Scalar item_type) {
    const std::int64_t count = integer(count_type);
    if (count < 0) fail("negative list count " + std::to_string(count));
    if (static_cast<std::uint64_t>(count) > remaining() / scalar_size(item_type))
      fail("list count " + std::to_string(count) + " exceeds what the remaining " + std::to_string(remaining()) +
           " bytes can hold (truncated data or a corrupt count)");
    return static_cast<std::uint64_t>(count);
  }

 private:
  void need(std::size_t bytes) {
    if (bytes > size_ - pos_) {
      value_offset_ = pos_;
      fail("truncated data: " + std::to_string(bytes) + " more bytes needed but only " +
           std::to_string(size_ - pos_) + " remain");
    }
  }

  const char* data_;
  std::size_t size_;
  std::size_t pos_;
  std::size_t value_offset_ = 0;
  const std::filesystem::path& name_;
  Context context_;
};

class AsciiReader {
 public:
  AsciiReader(std::span<const char> bytes, std::size_t offset, std::uint64_t first_line,
              const std::filesystem::path& name)
      : begin_(bytes.data()), p_(bytes.data() + offset), end_(bytes.data() + bytes.size()), line_(first_line),
        name_(name) {}

  std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  std::uint64_t line() const { return line_; }
  Context& context() { return context_; }

  [[noreturn]] void fail(const std::string& message) const {
    throw IoError(name_, context_.prefix() + message, at_line(token_line_));
  }
  //! At the last token read, by line and byte offset.
  [[noreturn]] void fail_located(const std::string& message) const {
    throw IoError(name_, context_.prefix() + message, FileLocation{token_line_, token_offset_});
  }

  double real(Scalar type) {
    const std::string_view text = token();
    if (is_integer(type)) return static_cast<double>(parse_integer(text, type));
    const char* first = text.data();
    const char* last = text.data() + text.size();
    if (first != last && *first == '+') ++first;
    if (type == Scalar::f32) {
      float value = 0;
      const auto [end, ec] = std::from_chars(first, last, value);
      if (ec != std::errc() || end != last) bad_number(text, type);
      return value;
    }
    double value = 0;
    const auto [end, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || end != last) bad_number(text, type);
    return value;
  }
  std::int64_t integer(Scalar type) { return parse_integer(token(), type); }
  void skip(Scalar type, std::uint64_t count = 1) {
    for (std::uint64_t i = 0; i < count; ++i) real(type);
  }
  std::uint64_t list_count(Scalar count_type, Scalar /*item_type*/) {
    const std::int64_t count = integer(count_type);
    if (count < 0) fail("negative list count " + std::to_string(count));
    // Every item needs at least one character and a separator.
    if (static_cast<std::uint64_t>(count) > remaining() / 2 + 1)
      fail("list count " + std::to_string(count) + " exceeds what the remaining " + std::to_string(remaining()) +
           " bytes can hold");
    return static_cast<std::uint64_t>(count);
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

  std::string_view token() {
    while (p_ != end_ && is_space(*p_)) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    token_line_ = line_;
    token_offset_ = offset();
    if (p_ == end_) fail("truncated data: unexpected end of file");
    const char* start = p_;
    while (p_ != end_ && !is_space(*p_)) ++p_;
    return {start, static_cast<std::size_t>(p_ - start)};
  }

  std::int64_t parse_integer(std::string_view text, Scalar type) {
    const char* first = text.data();
    const char* last = text.data() + text.size();
    if (first != last && *first == '+') ++first;
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || end != last) {
      // Some writers print integral values as "255.0"; accept those, nothing else.
      double real_value = 0;
      const auto [real_end, real_ec] = std::from_chars(first, last, real_value);
      if (real_ec != std::errc() || real_end != last || real_value != std::floor(real_value) ||
          std::abs(real_value) > 9.0e15)
        bad_number(text, type);
      value = static_cast<std::int64_t>(real_value);
    }
    if (value < scalar_min(type) || value > scalar_max(type))
      fail("value " + std::string(text) + " is out of range for type " + std::string(scalar_name(type)));
    return value;
  }

  [[noreturn]] void bad_number(std::string_view text, Scalar type) const {
    fail("expected a " + std::string(scalar_name(type)) + " value, found '" + std::string(text.substr(0, 40)) + "'");
  }

  const char* begin_;
  const char* p_;
  const char* end_;
  std::uint64_t line_;
  std::uint64_t token_line_ = 0;
  std::uint64_t token_offset_ = 0;
  const std::filesystem::path& name_;
  Context context_;
};

// Sequential walkers.

class ProgressReporter {
 public:
  ProgressReporter(const Progress* progress, std::size_t total_bytes) : progress_(progress), total_(total_bytes) {}
  void at(std::size_t offset) const {
    if (progress_ && total_ > 0)
      progress_->update("reading PLY", static_cast<double>(offset) / static_cast<double>(total_));
  }

 private:
  const Progress* progress_;
  std::size_t total_;
};

// exact: null, or where the coordinates go in double (VertexPlan::double_positions).
template <class Reader>
void walk_vertices(Reader& reader, const Element& element, const VertexPlan& plan, Mesh& mesh, Vec3d* exact,
                   const ProgressReporter& progress) {
  for (std::uint64_t i = 0; i < element.count; ++i) {
    reader.context().set(&element, i);
    if ((i & 0xffff) == 0) progress.at(reader.offset());
    Vec3f& position = mesh.positions[i];
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const Property& property = element.properties[k];
      if (property.is_list) {
        reader.skip(property.type, reader.list_count(property.count_type, property.type));
        continue;
      }
      const Role role = plan.roles[k];
      if (role == Role::none) {
        reader.skip(property.type);
        continue;
      }
      const double value = reader.real(property.type);
      switch (role) {
        case Role::x:
        case Role::y:
        case Role::z: {
          const float coordinate = static_cast<float>(value);
          if (!finite_float(coordinate))
            reader.fail("coordinate " + describe_float(value) + " is not a finite float");
          position[static_cast<int>(role) - static_cast<int>(Role::x)] = coordinate;
          if (exact) exact[i][static_cast<int>(role) - static_cast<int>(Role::x)] = value;
          break;
        }
        case Role::nx:
        case Role::ny:
        case Role::nz:
          mesh.normals[i][static_cast<int>(role) - static_cast<int>(Role::nx)] = static_cast<float>(value);
          break;
        case Role::red: mesh.colors[i].r = color_byte(value, property.type); break;
        case Role::green: mesh.colors[i].g = color_byte(value, property.type); break;
        case Role::blue: mesh.colors[i].b = color_byte(value, property.type); break;
        case Role::alpha: mesh.colors[i].a = color_byte(value, property.type); break;
        case Role::specular: mesh.materials[i].specular = color_byte(value, property.type); break;
        case Role::shininess: mesh.materials[i].shininess = clamp_to_byte(value); break;
        case Role::tu: mesh.uvs[i].x() = static_cast<float>(value); break;
        case Role::tv: mesh.uvs[i].y() = static_cast<float>(value); break;
        case Role::none:
        case Role::count: break;
      }
    }
  }
}

template <class Reader>
std::uint32_t read_index(Reader& reader, Scalar type, std::uint32_t vertex_count) {
  const std::int64_t index = reader.integer(type);
  if (index < 0 || static_cast<std::uint64_t>(index) >= vertex_count)
    reader.fail("vertex index " + std::to_string(index) + " out of range (" + std::to_string(vertex_count) +
                " vertices)");
  return static_cast<std::uint32_t>(index);
}

// Faces with a texcoord list or texnumber (the sequential walker only: such records have no fixed size).
// A texcoord list holds u v for each of the face's corners, or nothing (the face has no UVs).
template <class Reader>
void walk_textured_faces(Reader& reader, const Element& element, const IndexListPlan& plan, Mesh& mesh,
                         const ProgressReporter& progress, FaceAttributes& attributes) {
  const auto vertex_count = static_cast<std::uint32_t>(mesh.positions.size());
  std::vector<std::uint32_t> corners;
  std::vector<float> texcoords;
  for (std::uint64_t i = 0; i < element.count; ++i) {
    reader.context().set(&element, i);
    if ((i & 0xffff) == 0) progress.at(reader.offset());
    corners.clear();
    texcoords.clear();
    std::int64_t texnumber = 0;
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const Property& property = element.properties[k];
      const int index = static_cast<int>(k);
      if (index == plan.property) {
        const std::uint64_t count = reader.list_count(property.count_type, property.type);
        if (count < 3)
          reader.fail_located("a face with " + std::to_string(count) + " vertex indices (at least 3 are needed)");
        for (std::uint64_t j = 0; j < count; ++j) corners.push_back(read_index(reader, property.type, vertex_count));
      } else if (index == plan.texcoord) {
        const std::uint64_t count = reader.list_count(property.count_type, property.type);
        for (std::uint64_t j = 0; j < count; ++j) {
          const double value = reader.real(property.type);
          const auto f = static_cast<float>(value);
          if (!std::isfinite(f)) reader.fail("texture coordinate " + describe_float(value) + " is not a finite float");
          texcoords.push_back(f);
        }
      } else if (index == plan.texnumber) {
        texnumber = reader.integer(property.type);
      } else if (property.is_list) {
        reader.skip(property.type, reader.list_count(property.count_type, property.type));
      } else {
        reader.skip(property.type);
      }
    }
    const bool with_uvs = !texcoords.empty();
    if (with_uvs && texcoords.size() != 2 * corners.size())
      reader.fail_located("a texcoord list of " + std::to_string(texcoords.size()) + " values for a face of " +
                          std::to_string(corners.size()) + " vertices (expected u v per vertex)");
    for (std::size_t j = 2; j < corners.size(); ++j) {
      mesh.triangles.push_back({corners[0], corners[j - 1], corners[j]});
      attributes.corner_uv_present.push_back(with_uvs);
      for (std::size_t c : {std::size_t{0}, j - 1, j})
        attributes.corner_uvs.emplace_back(with_uvs ? texcoords[2 * c] : 0.0f, with_uvs ? texcoords[2 * c + 1] : 0.0f);
      if (plan.texnumber >= 0) {
        attributes.texnumbers.push_back(texnumber);
        attributes.texnumber_records.push_back(static_cast<std::int64_t>(i));
      }
    }
  }
}

// Polygons are fan-triangulated around their first vertex. A face with fewer than three indices is an
// error, as in OBJ: dropping it silently would hide a corrupt file or a miscounted header.
template <class Reader>
void walk_faces(Reader& reader, const Element& element, const IndexListPlan& plan, Mesh& mesh,
                const ProgressReporter& progress, FaceAttributes* attributes = nullptr) {
  if (attributes != nullptr && (plan.texcoord >= 0 || plan.texnumber >= 0)) {
    walk_textured_faces(reader, element, plan, mesh, progress, *attributes);
    return;
  }
  const auto vertex_count = static_cast<std::uint32_t>(mesh.positions.size());
  for (std::uint64_t i = 0; i < element.count; ++i) {
    reader.context().set(&element, i);
    if ((i & 0xffff) == 0) progress.at(reader.offset());
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const Property& property = element.properties[k];
      if (static_cast<int>(k) == plan.property) {
        const std::uint64_t count = reader.list_count(property.count_type, property.type);
        if (count < 3)
          reader.fail_located("a face with " + std::to_string(count) + " vertex indices (at least 3 are needed)");
        const std::uint32_t first = read_index(reader, property.type, vertex_count);
        std::uint32_t previous = read_index(reader, property.type, vertex_count);
        for (std::uint64_t j = 2; j < count; ++j) {
          const std::uint32_t current = read_index(reader, property.type, vertex_count);
          mesh.triangles.push_back({first, previous, current});
          previous = current;
        }
      } else if (property.is_list) {
        reader.skip(property.type, reader.list_count(property.count_type, property.type));
      } else {
        reader.skip(property.type);
      }
    }
  }
}

// Triangle strips: index -1 (or the all-ones uint) restarts a strip, as does each new record. Triangle k of
// a strip is (v[k], v[k+1], v[k+2]) for even k and (v[k+1], v[k], v[k+2]) for odd k, so all keep one
// orientation. Degenerate triangles, which strippers use to join strips, are not real faces and are dropped.
template <class Reader>
void walk_tristrips(Reader& reader, const Element& element, const IndexListPlan& plan, Mesh& mesh,
                    const ProgressReporter& progress) {
  const auto vertex_count = static_cast<std::uint32_t>(mesh.positions.size());
  for (std::uint64_t i = 0; i < element.count; ++i) {
    reader.context().set(&element, i);
    if ((i & 0xffff) == 0) progress.at(reader.offset());
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const Property& property = element.properties[k];
      if (static_cast<int>(k) != plan.property) {
        if (property.is_list)
          reader.skip(property.type, reader.list_count(property.count_type, property.type));
        else
          reader.skip(property.type);
        continue;
      }
      const std::uint64_t count = reader.list_count(property.count_type, property.type);
      const bool restart_is_all_ones = property.type == Scalar::u32;
      std::uint32_t a = 0, b = 0;
      int in_strip = 0;  // vertices of the current strip seen so far, capped at 2
      bool odd = false;
      for (std::uint64_t j = 0; j < count; ++j) {
        const std::int64_t index = reader.integer(property.type);
        if (index == -1 || (restart_is_all_ones && index == std::numeric_limits<std::uint32_t>::max())) {
          in_strip = 0;
          odd = false;
          continue;
        }
        if (index < 0 || static_cast<std::uint64_t>(index) >= vertex_count)
          reader.fail("vertex index " + std::to_string(index) + " out of range (" + std::to_string(vertex_count) +
                      " vertices)");
        const auto c = static_cast<std::uint32_t>(index);
        if (in_strip < 2) {
          (in_strip == 0 ? a : b) = c;
          ++in_strip;
          continue;
        }
        if (a != b && b != c && a != c) mesh.triangles.push_back(odd ? Triangle{b, a, c} : Triangle{a, b, c});
        a = b;
        b = c;
        odd = !odd;
      }
    }
  }
}

template <class Reader>
void walk_skip(Reader& reader, const Element& element, const ProgressReporter& progress) {
  if (element.properties.empty()) return;  // records without properties occupy no bytes
  for (std::uint64_t i = 0; i < element.count; ++i) {
    reader.context().set(&element, i);
    if ((i & 0xffff) == 0) progress.at(reader.offset());
    for (const Property& property : element.properties) {
      if (property.is_list)
        reader.skip(property.type, reader.list_count(property.count_type, property.type));
      else
        reader.skip(property.type);
    }
  }
}

// Binary fast paths.

// Decodes fixed-size vertex records [first, last). Returns false if a coordinate is not a finite float (the
// caller then reruns the sequential walker, which reports the first one).
template <bool Swap>
bool decode_vertex_records(const char* base, const VertexPlan& plan, std::size_t first, std::size_t last, Mesh& mesh,
                           Vec3d* exact) {
  const auto value_of = [](const char* record, const Field& f) { return load_real<Swap>(record + f.offset, f.type); };
  const Field& x = plan.field(Role::x);
  const Field& nx = plan.field(Role::nx);
  bool finite = true;
  for (std::size_t i = first; i < last; ++i) {
    const char* record = base + i * plan.stride;
    Vec3f& p = mesh.positions[i];
    if (!Swap && plan.packed_positions) {
      std::memcpy(p.data(), record + x.offset, 12);
    } else {
      const Vec3d d(value_of(record, x), value_of(record, plan.field(Role::y)), value_of(record, plan.field(Role::z)));
      p = d.cast<float>();
      if (exact) exact[i] = d;
    }
    // Branch-free on purpose (this loop runs at GB/s): bitwise and of the flags as integers.
    finite &= (unsigned{finite_float(p.x())} & unsigned{finite_float(p.y())} & unsigned{finite_float(p.z())}) != 0;
    if (plan.normals) {
      Vec3f& n = mesh.normals[i];
      if (!Swap && plan.packed_normals) {
        std::memcpy(n.data(), record + nx.offset, 12);
      } else {
        n.x() = static_cast<float>(value_of(record, nx));
        n.y() = static_cast<float>(value_of(record, plan.field(Role::ny)));
        n.z() = static_cast<float>(value_of(record, plan.field(Role::nz)));
      }
    }
    if (plan.colors) {
      Rgba8& c = mesh.colors[i];
      if (plan.packed_rgba) {
        std::memcpy(&c, record + plan.field(Role::red).offset, 4);
      } else if (plan.packed_rgb) {
        const char* rgb = record + plan.field(Role::red).offset;
        c.r = static_cast<std::uint8_t>(rgb[0]);
        c.g = static_cast<std::uint8_t>(rgb[1]);
        c.b = static_cast<std::uint8_t>(rgb[2]);
      } else {
        const auto channel = [&](Role role) {
          const Field& f = plan.field(role);
          return color_byte(value_of(record, f), f.type);
        };
        c.r = channel(Role::red);
        c.g = channel(Role::green);
        c.b = channel(Role::blue);
        if (plan.field(Role::alpha).present) c.a = channel(Role::alpha);
      }
    }
    if (plan.uvs) {
      mesh.uvs[i] = Vec2f(static_cast<float>(value_of(record, plan.field(Role::tu))),
                          static_cast<float>(value_of(record, plan.field(Role::tv))));
    }
    if (plan.materials) {
      Material& m = mesh.materials[i];
      const Field& specular = plan.field(Role::specular);
      const Field& shininess = plan.field(Role::shininess);
      if (specular.present) m.specular = color_byte(value_of(record, specular), specular.type);
      if (shininess.present) m.shininess = clamp_to_byte(value_of(record, shininess));
    }
  }
  return finite;
}

// Decodes face records [first, last) on the assumption that every one is a triangle. Returns false if a
// record is not (its count is not 3) or an index is out of range; the caller then falls back to the walker.
template <bool Swap, bool Packed32>
bool decode_triangle_records(const char* base, const IndexListPlan& plan, std::size_t first, std::size_t last,
                             std::uint32_t vertex_count, Triangle* out) {
  bool ok = true;
  const std::size_t index_size = scalar_size(plan.index_type);
  for (std::size_t i = first; i < last; ++i) {
    const char* record = base + i * plan.triangle_stride;
    const std::int64_t count = plan.count_type == Scalar::u8
                                   ? static_cast<std::int64_t>(static_cast<unsigned char>(record[plan.count_offset]))
                                   : load_integer<Swap>(record + plan.count_offset, plan.count_type);
    Triangle t;
    if constexpr (Packed32) {
      std::memcpy(t.data(), record + plan.indices_offset, 12);
    } else {
      for (int k = 0; k < 3; ++k) {
        const std::int64_t index = load_integer<Swap>(
            record + plan.indices_offset + static_cast<std::size_t>(k) * index_size, plan.index_type);
        t[static_cast<std::size_t>(k)] =
            index < 0 ? std::numeric_limits<std::uint32_t>::max() : static_cast<std::uint32_t>(index);
      }
    }
    ok &= (unsigned{count == 3} & unsigned{t[0] < vertex_count} & unsigned{t[1] < vertex_count} &
           unsigned{t[2] < vertex_count}) != 0;
    out[i] = t;
  }
  return ok;
}

// Runs decode(first, last) -> bool over [0, count) in parallel batches; false if any call returned false.
template <class Decode>
bool parallel_decode(std::size_t count, std::size_t base_offset, std::size_t record_bytes,
                     const ProgressReporter& progress, Decode&& decode) {
  std::atomic<bool> ok{true};
  for (std::size_t batch = 0; batch < count; batch += kBatchRecords) {
    const std::size_t batch_end = std::min(count, batch + kBatchRecords);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(batch, batch_end, kGrainRecords),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        if (!decode(range.begin(), range.end())) ok.store(false, std::memory_order_relaxed);
                      });
    if (!ok.load()) return false;
    progress.at(base_offset + batch_end * record_bytes);
  }
  return true;
}

template <bool Swap>
void read_binary_vertices(BinaryReader<Swap>& reader, const Element& element, const VertexPlan& plan, Mesh& mesh,
                          Vec3d* exact, const ProgressReporter& progress) {
  const std::size_t start = reader.offset();
  if (!plan.fixed) {
    walk_vertices(reader, element, plan, mesh, exact, progress);
    return;
  }
  const std::size_t count = static_cast<std::size_t>(element.count);
  if (count > reader.remaining() / std::max<std::size_t>(plan.stride, 1))
    reader.fail_at(start, "truncated data: " + std::to_string(count) + " vertex records of " +
                              std::to_string(plan.stride) + " bytes need more than the " +
                              std::to_string(reader.remaining()) + " bytes that remain");
  const char* base = reader.data() + start;
  const bool finite = parallel_decode(count, start, plan.stride, progress, [&](std::size_t first, std::size_t last) {
    return decode_vertex_records<Swap>(base, plan, first, last, mesh, exact);
  });
  if (!finite) walk_vertices(reader, element, plan, mesh, exact, progress);  // throws at the first bad coordinate
  reader.seek(start + count * plan.stride);
}

template <bool Swap>
void read_binary_faces(BinaryReader<Swap>& reader, const Element& element, const IndexListPlan& plan, Mesh& mesh,
                       const ProgressReporter& progress, FaceAttributes& attributes) {
  const std::size_t start = reader.offset();
  const std::size_t triangles_before = mesh.triangles.size();
  const std::size_t count = static_cast<std::size_t>(element.count);
  if (plan.fixed_others && count <= reader.remaining() / plan.triangle_stride) {
    const auto vertex_count = static_cast<std::uint32_t>(mesh.positions.size());
    mesh.triangles.resize(triangles_before + count);
    Triangle* out = mesh.triangles.data() + triangles_before;
    const char* base = reader.data() + start;
    // Signed indices copied as unsigned stay out of range only while the vertex count is below 2^31.
    const bool packed32 = !Swap && (plan.index_type == Scalar::u32 ||
                                    (plan.index_type == Scalar::i32 && vertex_count <= (std::uint32_t{1} << 31)));
    const auto decode = [&](std::size_t first, std::size_t last) {
      return packed32 ? decode_triangle_records<Swap, true>(base, plan, first, last, vertex_count, out)
                      : decode_triangle_records<Swap, false>(base, plan, first, last, vertex_count, out);
    };
    if (parallel_decode(count, start, plan.triangle_stride, progress, decode)) {
      reader.seek(start + count * plan.triangle_stride);
      return;
    }
    mesh.triangles.resize(triangles_before);
  }
  walk_faces(reader, element, plan, mesh, progress, &attributes);
}

template <bool Swap>
void skip_binary_element(BinaryReader<Swap>& reader, const Element& element, const ProgressReporter& progress) {
  if (!element.fixed_size()) {
    walk_skip(reader, element, progress);
    return;
  }
  const std::size_t stride = element.min_record_bytes();
  if (stride == 0) return;
  if (element.count > reader.remaining() / stride)
    reader.fail_at(reader.offset(), "truncated data: element '" + element.name + "' needs " +
                                        std::to_string(element.count) + " records of " + std::to_string(stride) +
                                        " bytes but only " + std::to_string(reader.remaining()) + " bytes remain");
  reader.seek(reader.offset() + static_cast<std::size_t>(element.count) * stride);
}

// The whole read.

struct ElementPlans {
  std::optional<VertexPlan> vertices;
  std::vector<std::optional<IndexListPlan>> index_lists;  // per element: face and tristrips
};

// Refuses header counts the data cannot possibly hold, before anything is allocated.
void check_counts_fit(const Header& header, std::size_t data_bytes, const std::filesystem::path& name) {
  std::uint64_t needed = 0;
  for (const Element& element : header.elements) {
    if (element.properties.empty()) continue;
    // Binary: every list at least its count. Ascii: every value at least one character and a separator.
    const std::uint64_t min_record = header.encoding == Encoding::ascii ? 2 * element.properties.size()
                                                                        : element.min_record_bytes();
    const std::uint64_t limit = data_bytes + (header.encoding == Encoding::ascii ? 1 : 0);
    if (element.count > (limit - std::min(needed, limit)) / min_record)
      throw IoError(name,
                    "element '" + element.name + "' declares " + std::to_string(element.count) +
                        " records (at least " + std::to_string(min_record) + " bytes each), more than the " +
                        std::to_string(data_bytes) + " bytes of data can hold",
                    at_line(element.header_line));
    needed += element.count * min_record;
  }
}

// Data left after the last element the header declares means the header's counts are wrong (or the file
// is two files run together): refused like a short body. Trailing whitespace is accepted, since text
// editors and some writers end a file with a newline.
void check_no_trailing_data(std::span<const char> bytes, std::size_t offset, std::optional<std::uint64_t> line,
                            const std::filesystem::path& name) {
  std::size_t i = offset;
  while (i < bytes.size()) {
    const char c = bytes[i];
    if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
    if (c == '\n' && line) ++*line;
    ++i;
  }
  if (i == bytes.size()) return;
  throw IoError(name,
                std::to_string(bytes.size() - i) +
                    " bytes of data after the last element the header declares (do its vertex or face counts "
                    "fall short of the data?)",
                FileLocation{line, i});
}

template <class Reader>
void read_elements_sequential(Reader& reader, const Header& header, const ElementPlans& plans, Mesh& mesh,
                              Vec3d* exact, const ProgressReporter& progress, FaceAttributes& attributes) {
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const Element& element = header.elements[e];
    if (element.name == "vertex")
      walk_vertices(reader, element, *plans.vertices, mesh, exact, progress);
    else if (element.name == "face")
      walk_faces(reader, element, *plans.index_lists[e], mesh, progress, &attributes);
    else if (element.name == "tristrips")
      walk_tristrips(reader, element, *plans.index_lists[e], mesh, progress);
    else
      walk_skip(reader, element, progress);
  }
}

template <bool Swap>
void read_binary(std::span<const char> bytes, const Header& header, const ElementPlans& plans, Mesh& mesh,
                 Vec3d* exact, const std::filesystem::path& name, const ProgressReporter& progress,
                 FaceAttributes& attributes) {
  BinaryReader<Swap> reader(bytes, header.data_offset, name);
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const Element& element = header.elements[e];
    reader.context().set(nullptr, 0);
    if (element.name == "vertex")
      read_binary_vertices(reader, element, *plans.vertices, mesh, exact, progress);
    else if (element.name == "face")
      read_binary_faces(reader, element, *plans.index_lists[e], mesh, progress, attributes);
    else if (element.name == "tristrips")
      walk_tristrips(reader, element, *plans.index_lists[e], mesh, progress);
    else
      skip_binary_element(reader, element, progress);
  }
  check_no_trailing_data(bytes, reader.offset(), std::nullopt, name);
}

// Page faults dominate filling fresh arrays of hundreds of MB (more so in a VM); transparent huge pages cut
// their number 512-fold. The advice covers only whole 2 MiB pages inside the vector's own allocation and
// changes no contents, so it is safe on memory the allocator owns; it is a hint, and failure is harmless.
template <class T>
void reserve_with_huge_pages(std::vector<T>& v, std::size_t count) {
  v.reserve(count);
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t end = begin + v.capacity() * sizeof(T);
  const std::uintptr_t first = (begin + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t last = end & ~(kHugePage - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

// Writing.

template <class T>
void store_le(char* out, T value) {
  if constexpr (kHostLittleEndian || sizeof(T) == 1) {
    std::memcpy(out, &value, sizeof value);
  } else {
    using Bits = std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                    std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;
    Bits bits = std::bit_cast<Bits>(value);
    if constexpr (sizeof(T) == 2) bits = __builtin_bswap16(bits);
    if constexpr (sizeof(T) == 4) bits = __builtin_bswap32(bits);
    if constexpr (sizeof(T) == 8) bits = __builtin_bswap64(bits);
    std::memcpy(out, &bits, sizeof bits);
  }
}

char* put_float(char* out, float value) { return std::to_chars(out, out + 32, value).ptr; }
char* put_double(char* out, double value) { return std::to_chars(out, out + 32, value).ptr; }
char* put_uint(char* out, std::uint32_t value) { return std::to_chars(out, out + 16, value).ptr; }

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// Encodes records in parallel chunks and writes them to the sink in order. encode(first, last, out) writes
// at most (last - first) * max_record_bytes bytes at out and returns {bytes written, first invalid record or
// kNone}; on an invalid record nothing more is written and invalid(record) is thrown.
template <class Encode, class Invalid>
void write_records(std::size_t count, std::size_t max_record_bytes, ByteSink& sink, const Progress* progress,
                   double progress_from, double progress_to, Encode&& encode, Invalid&& invalid) {
  const std::size_t chunk_records = std::max<std::size_t>(1, (std::size_t{1} << 20) / max_record_bytes);
  constexpr std::size_t kChunksPerBatch = 8;
  struct Chunk {
    std::unique_ptr<char[]> bytes;
    std::size_t size = 0;
    std::size_t invalid = kNone;
  };
  std::vector<Chunk> chunks(std::min(kChunksPerBatch, (count + chunk_records - 1) / chunk_records));
  // The slack lets std::to_chars be given a generous end pointer; it never writes past a record's bound.
  for (Chunk& chunk : chunks) chunk.bytes = std::make_unique<char[]>(chunk_records * max_record_bytes + 64);
  for (std::size_t batch = 0; batch < count; batch += chunk_records * kChunksPerBatch) {
    const std::size_t used = std::min(chunks.size(), (count - batch + chunk_records - 1) / chunk_records);
    tbb::parallel_for(std::size_t{0}, used, [&](std::size_t c) {
      const std::size_t first = batch + c * chunk_records;
      const std::size_t last = std::min(count, first + chunk_records);
      const auto [size, bad] = encode(first, last, chunks[c].bytes.get());
      chunks[c].size = size;
      chunks[c].invalid = bad;
    });
    for (std::size_t c = 0; c < used; ++c)
      if (chunks[c].invalid != kNone) invalid(chunks[c].invalid);
    for (std::size_t c = 0; c < used; ++c) sink.write(chunks[c].bytes.get(), chunks[c].size);
    const double done = static_cast<double>(std::min(count, batch + chunk_records * kChunksPerBatch)) /
                        static_cast<double>(count);
    report(progress, "writing PLY", progress_from + (progress_to - progress_from) * done);
  }
}

// Texture coordinates by corner from the face texcoord lists (one UV per distinct vertex and UV pair, so a
// vertex has several only where the file gives it several: a seam), else from the per-vertex texture_u/v;
// the TextureFile images, and texnumber as face_textures.
void finish_ply_textures(Mesh& mesh, const Header& header, const FaceAttributes& attributes,
                         const std::filesystem::path& name, const ReadOptions& options) {
  const bool face_uvs = !attributes.corner_uvs.empty() &&
                        attributes.corner_uvs.size() == 3 * mesh.triangles.size() &&
                        std::find(attributes.corner_uv_present.begin(), attributes.corner_uv_present.end(), true) !=
                            attributes.corner_uv_present.end();
  if (face_uvs) {
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> by_vertex;  // vertex -> its uv indices
    mesh.uvs.clear();
    mesh.uv_triangles.resize(mesh.triangles.size());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      for (std::size_t k = 0; k < 3; ++k) {
        const Vec2f uv = attributes.corner_uvs[3 * f + k];
        std::vector<std::uint32_t>& known = by_vertex[mesh.triangles[f][k]];
        std::uint32_t index = std::numeric_limits<std::uint32_t>::max();
        for (std::uint32_t candidate : known)
          if (texture_io::same_uv(mesh.uvs[candidate], uv)) index = candidate;
        if (index == std::numeric_limits<std::uint32_t>::max()) {
          index = static_cast<std::uint32_t>(mesh.uvs.size());
          mesh.uvs.push_back(uv);
          known.push_back(index);
        }
        mesh.uv_triangles[f][k] = index;
      }
    }
  } else if (!mesh.uvs.empty()) {
    if (mesh.triangles.empty()) {
      mesh.uvs.clear();  // texture coordinates no face uses
    } else {
      mesh.uv_triangles = mesh.triangles;
    }
  }
  if (!mesh.has_uvs() || header.texture_files.empty()) return;
  std::vector<std::optional<Texture>> loaded;
  bool any = false;
  for (const std::string& file : header.texture_files) {
    loaded.push_back(texture_io::load_texture(file, options, name));
    any |= loaded.back().has_value();
  }
  if (!any) return;
  for (std::size_t t = 0; t < loaded.size(); ++t)
    mesh.textures.push_back(loaded[t] ? std::move(*loaded[t]) : texture_io::flat_color_texture(header.texture_files[t]));
  if (mesh.textures.size() > 1 && attributes.texnumbers.size() == mesh.triangles.size()) {
    mesh.face_textures.resize(mesh.triangles.size());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      const std::int64_t number = attributes.texnumbers[f];
      if (number < 0 || static_cast<std::uint64_t>(number) >= mesh.textures.size())
        throw IoError(name, "face " + std::to_string(attributes.texnumber_records[f]) + " has texnumber " +
                                std::to_string(number) + " but the header names " +
                                std::to_string(mesh.textures.size()) + " TextureFile images");
      mesh.face_textures[f] = static_cast<std::uint16_t>(number);
    }
  }
}

}  // namespace

Mesh read_ply(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options) {
  const Header header = parse_header(bytes, name);

  ElementPlans plans;
  plans.index_lists.resize(header.elements.size());
  const Element* vertex_element = nullptr;
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const Element& element = header.elements[e];
    if (element.name == "vertex") {
      if (element.count > kMaxVertices)
        throw IoError(name, "vertex count " + std::to_string(element.count) + " exceeds the limit of 2^32 - 1",
                      at_line(element.header_line));
      plans.vertices = plan_vertices(element, name);
      vertex_element = &element;
    } else if (element.name == "face" || element.name == "tristrips") {
      plans.index_lists[e] = plan_index_list(element, name);
    }
  }
  if (!vertex_element) throw IoError(name, "bad header: no 'vertex' element", at_line(header.end_header_line));
  check_counts_fit(header, bytes.size() - header.data_offset, name);
  if (options.check_memory) {
    std::uint64_t faces = 0;
    for (const auto& element : header.elements)
      if (element.name == "face" || element.name == "tristrips") faces += element.count;
    const std::uint64_t vertices = vertex_element->count;
    const std::uint64_t per_vertex = sizeof(Vec3f) + (plans.vertices->double_positions ? sizeof(Vec3d) : 0) +
                                     (plans.vertices->normals ? sizeof(Vec3f) : 0) +
                                     (plans.vertices->colors ? sizeof(Rgba8) : 0) +
                                     (plans.vertices->materials ? sizeof(Material) : 0);
    check_bytes_fit(vertices * per_vertex + faces * sizeof(Triangle), name.string(),
                    "the " + std::to_string(vertices) + " vertices and " + std::to_string(faces) +
                        " faces its header announces",
                    options.available_memory_bytes);
  }

  Mesh mesh;
  mesh.units = header.units;
  const auto vertex_count = static_cast<std::size_t>(vertex_element->count);
  reserve_with_huge_pages(mesh.positions, vertex_count);
  mesh.positions.resize(vertex_count);
  if (plans.vertices->normals) {
    reserve_with_huge_pages(mesh.normals, vertex_count);
    mesh.normals.resize(vertex_count);
  }
  if (plans.vertices->colors) {
    reserve_with_huge_pages(mesh.colors, vertex_count);
    mesh.colors.resize(vertex_count, kDefaultColor);
  }
  if (plans.vertices->materials) mesh.materials.resize(vertex_count, kDefaultMaterial);
  if (plans.vertices->uvs) mesh.uvs.resize(vertex_count, Vec2f::Zero());
  for (const Element& element : header.elements)
    if (element.name == "face") reserve_with_huge_pages(mesh.triangles, static_cast<std::size_t>(element.count));

  // Double coordinates are kept in double until the global shift is known (Mesh::global_shift).
  std::vector<Vec3d> exact(plans.vertices->double_positions ? vertex_count : 0, Vec3d::Zero());
  Vec3d* const exact_data = exact.empty() ? nullptr : exact.data();
  const ProgressReporter progress(options.progress, bytes.size());
  FaceAttributes attributes;
  switch (header.encoding) {
    case Encoding::ascii: {
      AsciiReader reader(bytes, header.data_offset, header.end_header_line + 1, name);
      read_elements_sequential(reader, header, plans, mesh, exact_data, progress, attributes);
      check_no_trailing_data(bytes, reader.offset(), reader.line(), name);
      break;
    }
    case Encoding::binary_little_endian:
      read_binary<!kHostLittleEndian>(bytes, header, plans, mesh, exact_data, name, progress, attributes);
      break;
    case Encoding::binary_big_endian:
      read_binary<kHostLittleEndian>(bytes, header, plans, mesh, exact_data, name, progress, attributes);
      break;
  }
  if (const Vec3d shift = choose_global_shift(exact); shift != Vec3d::Zero()) {
    for (std::size_t i = 0; i < vertex_count; ++i) mesh.positions[i] = (exact[i] - shift).cast<float>();
    mesh.global_shift = shift;
    mesh.source_positions = std::move(exact);
  }
  finish_ply_textures(mesh, header, attributes, name, options);
  progress.at(bytes.size());
  return mesh;
}

void write_ply(const Mesh& mesh, ByteSink& sink, const WriteOptions& options, const std::filesystem::path& name) {
  const std::size_t n = mesh.positions.size();
  if (n > kMaxVertices) throw InvalidInput("mesh has " + std::to_string(n) + " vertices, more than 2^32 - 1");
  const auto check_size = [n](std::size_t size, const char* what) {
    if (size != 0 && size != n)
      throw InvalidInput("mesh has " + std::to_string(size) + " " + what + " for " + std::to_string(n) + " vertices");
  };
  check_size(mesh.normals.size(), "normals");
  check_size(mesh.colors.size(), "colours");
  check_size(mesh.materials.size(), "materials");
  const bool labels = !options.face_labels.empty();
  if (labels && options.face_labels.size() != mesh.triangles.size())
    throw InvalidInput(std::to_string(options.face_labels.size()) + " face labels for " +
                       std::to_string(mesh.triangles.size()) + " faces");
  if (labels && (options.face_label_name.empty() ||
                 options.face_label_name.find_first_of(" \t\r\n") != std::string::npos))
    throw InvalidInput("face label property name '" + options.face_label_name + "' is empty or has blanks");
  const bool normals = options.normals && mesh.has_normals();
  const bool colors = mesh.has_colors();
  const bool materials = mesh.has_materials();
  // A shifted mesh is written in its file's coordinates, in double, so the shift costs no precision.
  const bool doubles = mesh.global_shift != Vec3d::Zero();
  // PLY "int" indices reach 2^31 - 1; larger meshes need "uint".
  const bool uint_indices = n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max());

  std::string header = "ply\nformat ";
  header += options.ascii ? "ascii" : "binary_little_endian";
  header += " 1.0\ncomment written by scanpaint\n";
  if (mesh.units != LengthUnit::unknown) header += "comment units " + std::string(to_string(mesh.units)) + "\n";
  // Texture coordinates by corner as MeshLab writes them: a face texcoord list (u v per corner), the images
  // as `comment TextureFile` (written beside the PLY by write_mesh) and texnumber when there are several.
  const bool uvs = mesh.has_uvs();
  const bool texnumber = uvs && mesh.textures.size() > 1;
  if (uvs)
    for (std::size_t t = 0; t < mesh.textures.size(); ++t)
      header += "comment TextureFile " + texture_io::texture_file_name(name, t, mesh.textures.size()) + "\n";
  header += "element vertex " + std::to_string(n) + "\n";
  header += doubles ? "property double x\nproperty double y\nproperty double z\n"
                    : "property float x\nproperty float y\nproperty float z\n";
  if (normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  if (materials) header += "property uchar specular\nproperty uchar shininess\n";
  header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
  header += uint_indices ? "property list uchar uint vertex_indices\n" : "property list uchar int vertex_indices\n";
  if (labels) header += "property uint " + options.face_label_name + "\n";
  if (uvs) header += "property list uchar float texcoord\n";
  if (texnumber) header += "property int texnumber\n";
  header += "end_header\n";
  sink.write(header);

  const auto invalid_vertex = [](std::size_t v) -> void {
    throw InvalidInput("vertex " + std::to_string(v) + " has a non-finite position");
  };
  const auto invalid_face = [&mesh, n](std::size_t f) -> void {
    for (std::uint32_t v : mesh.triangles[f])
      if (v >= n)
        throw InvalidInput("face " + std::to_string(f) + " uses vertex " + std::to_string(v) + " of " +
                           std::to_string(n));
  };
  const auto face_invalid = [n](const Triangle& t) { return t[0] >= n || t[1] >= n || t[2] >= n; };
  const double vertex_share =
      static_cast<double>(n) / static_cast<double>(std::max<std::size_t>(1, n + mesh.triangles.size()));

  if (options.ascii) {
    // Shortest round-trip formatting (std::to_chars) makes ascii floats read back bit-exact.
    const std::size_t max_vertex_bytes =
        3 * (doubles ? 25 : 16) + (normals ? 3 * 16 : 0) + (colors ? 4 * 4 : 0) + (materials ? 2 * 4 : 0) + 1;
    write_records(
        n, max_vertex_bytes, sink, options.progress, 0.0, vertex_share,
        [&](std::size_t first, std::size_t last, char* out) -> std::pair<std::size_t, std::size_t> {
          char* p = out;
          for (std::size_t i = first; i < last; ++i) {
            const Vec3f& v = mesh.positions[i];
            if (!v.allFinite()) return {static_cast<std::size_t>(p - out), i};
            if (doubles) {
              const Vec3d d = file_position(mesh, i);
              p = put_double(p, d.x());
              *p++ = ' ';
              p = put_double(p, d.y());
              *p++ = ' ';
              p = put_double(p, d.z());
            } else {
              p = put_float(p, v.x());
              *p++ = ' ';
              p = put_float(p, v.y());
              *p++ = ' ';
              p = put_float(p, v.z());
            }
            if (normals)
              for (int k = 0; k < 3; ++k) {
                *p++ = ' ';
                p = put_float(p, mesh.normals[i][k]);
              }
            if (colors) {
              const Rgba8& c = mesh.colors[i];
              for (std::uint8_t channel : {c.r, c.g, c.b, c.a}) {
                *p++ = ' ';
                p = put_uint(p, channel);
              }
            }
            if (materials) {
              *p++ = ' ';
              p = put_uint(p, mesh.materials[i].specular);
              *p++ = ' ';
              p = put_uint(p, mesh.materials[i].shininess);
            }
            *p++ = '\n';
          }
          return {static_cast<std::size_t>(p - out), kNone};
        },
        invalid_vertex);
    write_records(
        mesh.triangles.size(), 2 + 3 * 11 + (labels ? 11 : 0) + (uvs ? 2 + 6 * 16 : 0) + (texnumber ? 7 : 0) + 1, sink,
        options.progress, vertex_share, 1.0,
        [&](std::size_t first, std::size_t last, char* out) -> std::pair<std::size_t, std::size_t> {
          char* p = out;
          for (std::size_t f = first; f < last; ++f) {
            const Triangle& t = mesh.triangles[f];
            if (face_invalid(t)) return {static_cast<std::size_t>(p - out), f};
            *p++ = '3';
            for (std::uint32_t v : t) {
              *p++ = ' ';
              p = put_uint(p, v);
            }
            if (labels) {
              *p++ = ' ';
              p = put_uint(p, options.face_labels[f]);
            }
            if (uvs) {
              *p++ = ' ';
              *p++ = '6';
              for (std::uint32_t c : mesh.uv_triangles[f]) {
                for (int k = 0; k < 2; ++k) {
                  *p++ = ' ';
                  p = put_float(p, mesh.uvs[c][k]);
                }
              }
            }
            if (texnumber) {
              *p++ = ' ';
              p = put_uint(p, mesh.face_texture(f));
            }
            *p++ = '\n';
          }
          return {static_cast<std::size_t>(p - out), kNone};
        },
        invalid_face);
    return;
  }

  const std::size_t position_bytes = doubles ? 24 : 12;
  const std::size_t vertex_bytes = position_bytes + (normals ? 12 : 0) + (colors ? 4 : 0) + (materials ? 2 : 0);
  write_records(
      n, vertex_bytes, sink, options.progress, 0.0, vertex_share,
      [&](std::size_t first, std::size_t last, char* out) -> std::pair<std::size_t, std::size_t> {
        char* p = out;
        for (std::size_t i = first; i < last; ++i) {
          const Vec3f& v = mesh.positions[i];
          if (!(finite_float(v.x()) && finite_float(v.y()) && finite_float(v.z())))
            return {static_cast<std::size_t>(p - out), i};
          if (doubles) {
            const Vec3d d = file_position(mesh, i);
            for (int k = 0; k < 3; ++k) store_le(p + 8 * k, d[k]);
          } else {
            for (int k = 0; k < 3; ++k) store_le(p + 4 * k, v[k]);
          }
          p += position_bytes;
          if (normals) {
            for (int k = 0; k < 3; ++k) store_le(p + 4 * k, mesh.normals[i][k]);
            p += 12;
          }
          if (colors) {
            std::memcpy(p, &mesh.colors[i], 4);
            p += 4;
          }
          if (materials) {
            p[0] = static_cast<char>(mesh.materials[i].specular);
            p[1] = static_cast<char>(mesh.materials[i].shininess);
            p += 2;
          }
        }
        return {static_cast<std::size_t>(p - out), kNone};
      },
      invalid_vertex);
  const std::size_t label_bytes = labels ? 17 : 13;
  const std::size_t face_bytes = label_bytes + (uvs ? 25 : 0) + (texnumber ? 4 : 0);
  write_records(
      mesh.triangles.size(), face_bytes, sink, options.progress, vertex_share, 1.0,
      [&](std::size_t first, std::size_t last, char* out) -> std::pair<std::size_t, std::size_t> {
        char* p = out;
        for (std::size_t f = first; f < last; ++f) {
          const Triangle& t = mesh.triangles[f];
          if (face_invalid(t)) return {static_cast<std::size_t>(p - out), f};
          *p = 3;
          for (int k = 0; k < 3; ++k) store_le(p + 1 + 4 * k, t[static_cast<std::size_t>(k)]);
          if (labels) store_le(p + 13, options.face_labels[f]);
          if (uvs) {
            p[label_bytes] = 6;
            for (int k = 0; k < 3; ++k)
              for (int c = 0; c < 2; ++c)
                store_le(p + label_bytes + 1 + 8 * k + 4 * c, mesh.uvs[mesh.uv_triangles[f][static_cast<std::size_t>(k)]][c]);
          }
          if (texnumber) store_le(p + label_bytes + 25, static_cast<std::int32_t>(mesh.face_texture(f)));
          p += face_bytes;
        }
        return {static_cast<std::size_t>(p - out), kNone};
      },
      invalid_face);
}

}  // namespace scanpaint::io
