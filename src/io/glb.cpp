// glTF 2.0 binary (.glb): a 12-byte header, a JSON chunk and a BIN chunk. The container is small enough to
// handle directly with nlohmann::json, which lets every offset in the file be checked against the data
// before it is used and lets the writer stream the mesh arrays without copying them.
//
// Written: one mesh, one primitive (TRIANGLES, or POINTS for a mesh without faces) with POSITION (float
// VEC3, min/max), NORMAL (float VEC3), COLOR_0 (normalized ubyte VEC4), _SCANPAINT_MATERIAL (normalized
// ubyte VEC2 at stride 4: specular, shininess) and UNSIGNED_INT indices; the units in asset.extras.
// Read: every primitive of every mesh, in order, concatenated. Node transforms are not applied: the
// vertices are the file's own, in file order. Colours are taken as stored (no sRGB conversion), so bytes
// round-trip exactly.
//
// Textures: TEXCOORD_0 (float, or normalized unsigned byte/short, VEC2) is read per vertex, and the image of
// each primitive's material pbrMetallicRoughness.baseColorTexture (a bufferView with image/png or
// image/jpeg, or a uri relative to ReadOptions::external_files) becomes a texture, one per distinct image,
// with Mesh::face_textures when primitives use several. glTF puts texture coordinate (0, 0) at the top-left
// of the image where scanpaint (as OBJ) puts it at the bottom-left: rather than flip v (1 - v, which is not
// exact in float), the reader flips the image's rows and keeps the texture coordinates as stored, and the
// writer does the same in reverse, so both round-trip bit for bit. A missing or undecodable image is a
// warning; the mesh loads with its UVs (a primitive with no image gets a 1x1 white texture when others
// have one). Primitives that share their attribute accessors share their vertices.
// Written, for a textured mesh: TEXCOORD_0 (float VEC2), one primitive per run of faces with the same
// texture (sharing the vertex accessors), each with a material whose baseColorTexture is the texture as an
// embedded PNG. glTF has one texture coordinate per vertex, so a vertex with several (a seam) is written
// once per texture coordinate: the copies come after the mesh's vertices, and asset.extras names the
// original of each (scanpaint_vertex_count, scanpaint_source_vertices: an accessor of unsigned ints), so
// that scanpaint reads back the mesh's own vertices while other readers see an ordinary split mesh. The
// painted specular and shininess stay the per-vertex _SCANPAINT_MATERIAL attribute (scanpaint has no
// texture of them yet); the materials say metallicFactor 0 (a dielectric, as paint is), roughness 1.
//
// Refused, by name: required extensions other than material, texture and light ones
// (Draco, meshopt, quantization), and accessors whose data is not in a bufferView (sparse, extension-only).

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/memory.h"
#include "io/formats.h"
#include "io/texture_files.h"

namespace scanpaint::io {
namespace {

using nlohmann::json;

static_assert(std::endian::native == std::endian::little, "glTF is little-endian; add byte swapping");
static_assert(sizeof(Vec3f) == 12 && sizeof(Rgba8) == 4 && sizeof(Triangle) == 12,
              "the writer streams these arrays as tightly packed glTF elements");

constexpr std::uint32_t kMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;
constexpr std::size_t kHeaderBytes = 12;
constexpr std::size_t kChunkHeaderBytes = 8;

constexpr int kByte = 5120;
constexpr int kUnsignedByte = 5121;
constexpr int kShort = 5122;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;

constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

constexpr int kModePoints = 0;
constexpr int kModeTriangles = 4;
constexpr int kModeTriangleStrip = 5;
constexpr int kModeTriangleFan = 6;

// A real file needs at least 12 bytes a vertex and 4 bytes a triangle (a strip); shared accessors can
// multiply that, but not by more than this.
constexpr std::size_t kMaxVerticesPerFileByte = 4;

constexpr const char* kMaterialAttribute = "_SCANPAINT_MATERIAL";
constexpr const char* kUnitsExtra = "scanpaint_units";
// A shifted mesh (Mesh::global_shift) keeps the shift here, and as its node's translation for other viewers.
constexpr const char* kShiftExtra = "scanpaint_global_shift";
constexpr const char* kVertexCountExtra = "scanpaint_vertex_count";
constexpr const char* kSourceVerticesExtra = "scanpaint_source_vertices";

std::size_t component_bytes(int component_type) {
  switch (component_type) {
    case kByte:
    case kUnsignedByte:
      return 1;
    case kShort:
    case kUnsignedShort:
      return 2;
    case kUnsignedInt:
    case kFloat:
      return 4;
    default:
      return 0;
  }
}

std::size_t component_count(std::string_view type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

std::size_t padded4(std::size_t n) { return (n + 3) & ~std::size_t{3}; }

template <class T>
T load(const char* p) {
  T value;
  std::memcpy(&value, p, sizeof value);
  return value;
}

// v.resize(n, value) with geometric growth (primitives are appended one by one) and huge pages for the
// new storage, whose first touch otherwise costs more than the copy.
template <class T>
void grow(std::vector<T>& v, std::size_t n, const T& value = T()) {
  if (n > v.capacity()) {
    std::vector<T> fresh;
    fresh.reserve(std::max(n, 2 * v.capacity()));
    advise_huge_pages(fresh.data(), fresh.capacity() * sizeof(T));
    fresh.insert(fresh.end(), v.begin(), v.end());
    v.swap(fresh);
  }
  v.resize(n, value);
}

void append_u32(std::string& out, std::uint32_t value) {
  char bytes[4];
  std::memcpy(bytes, &value, 4);
  out.append(bytes, 4);
}

struct BufferView {
  const char* data = nullptr;
  std::size_t length = 0;
  std::size_t stride = 0;  // 0: tightly packed
  std::uint64_t file_offset = 0;
};

struct Accessor {
  std::size_t index = 0;
  const char* data = nullptr;  // null only for an empty accessor (count 0)
  std::size_t count = 0;
  std::size_t stride = 0;
  int component_type = 0;
  std::size_t components = 0;
  bool normalized = false;
  std::uint64_t file_offset = 0;

  const char* element(std::size_t i) const { return data + i * stride; }
  std::uint64_t element_offset(std::size_t i) const { return file_offset + i * stride; }

  // One component as a number, normalized integers mapped to [0, 1] (unsigned) or [-1, 1] (signed).
  double component(std::size_t i, std::size_t c) const {
    if (data == nullptr) return 0.0;
    const char* p = element(i) + c * component_bytes(component_type);
    switch (component_type) {
      case kByte: {
        const double v = load<std::int8_t>(p);
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case kUnsignedByte: {
        const double v = load<std::uint8_t>(p);
        return normalized ? v / 255.0 : v;
      }
      case kShort: {
        const double v = load<std::int16_t>(p);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case kUnsignedShort: {
        const double v = load<std::uint16_t>(p);
        return normalized ? v / 65535.0 : v;
      }
      case kUnsignedInt:
        return load<std::uint32_t>(p);
      case kFloat:
        return load<float>(p);
      default:
        return 0.0;
    }
  }
  std::uint32_t index_value(std::size_t i) const {
    if (data == nullptr) return 0;
    const char* p = element(i);
    switch (component_type) {
      case kUnsignedByte:
        return load<std::uint8_t>(p);
      case kUnsignedShort:
        return load<std::uint16_t>(p);
      default:
        return load<std::uint32_t>(p);
    }
  }
};

class GlbReader {
 public:
  GlbReader(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options)
      : bytes_(bytes), name_(name), options_(options) {}

  Mesh read() {
    read_container();
    if (!doc_.is_object()) fail_json("the JSON chunk is not an object");
    check_required_extensions();
    read_units();
    const json* meshes = optional_array(doc_, "meshes", "the document");
    if (meshes != nullptr) {
      for (std::size_t m = 0; m < meshes->size(); ++m) {
        const json& gltf_mesh = (*meshes)[m];
        const std::string context = "mesh " + std::to_string(m);
        if (!gltf_mesh.is_object()) fail_json(context + " is not an object");
        const json* primitives = optional_array(gltf_mesh, "primitives", context);
        if (primitives == nullptr) continue;
        for (std::size_t p = 0; p < primitives->size(); ++p) {
          read_primitive((*primitives)[p], context + " primitive " + std::to_string(p));
          report(options_.progress, "reading GLB",
                 static_cast<double>(m + 1) / static_cast<double>(meshes->size()));
        }
      }
    }
    if (!normals_complete_) mesh_.normals.clear();
    finish_textures();
    rejoin_seam_copies();
    report(options_.progress, "reading GLB", 1.0);
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail_at(std::uint64_t offset, const std::string& message) const {
    throw IoError(name_, message, {{}, offset});
  }
  // Structural JSON problems are reported at the start of the JSON chunk.
  [[noreturn]] void fail_json(const std::string& message) const { fail_at(json_offset_, message); }

  void read_container() {
    if (bytes_.size() < kHeaderBytes) {
      fail_at(bytes_.size(), "truncated GLB: " + std::to_string(bytes_.size()) + " bytes, shorter than the header");
    }
    if (load<std::uint32_t>(bytes_.data()) != kMagic) fail_at(0, "not a GLB file (the magic is not 'glTF')");
    const auto version = load<std::uint32_t>(bytes_.data() + 4);
    if (version != 2) fail_at(4, "unsupported glTF container version " + std::to_string(version));
    const auto length = load<std::uint32_t>(bytes_.data() + 8);
    if (length > bytes_.size()) {
      fail_at(8, "truncated GLB: the header declares " + std::to_string(length) + " bytes but the file has " +
                     std::to_string(bytes_.size()));
    }
    std::size_t offset = kHeaderBytes;
    bool first = true;
    while (offset < length) {
      if (length - offset < kChunkHeaderBytes) fail_at(offset, "truncated GLB chunk header");
      const auto chunk_length = load<std::uint32_t>(bytes_.data() + offset);
      const auto chunk_type = load<std::uint32_t>(bytes_.data() + offset + 4);
      const std::size_t data_offset = offset + kChunkHeaderBytes;
      if (chunk_length > length - data_offset) {
        fail_at(offset, "truncated GLB: a chunk declares " + std::to_string(chunk_length) + " bytes but only " +
                            std::to_string(length - data_offset) + " follow");
      }
      if (first) {
        if (chunk_type != kChunkJson) fail_at(offset + 4, "the first GLB chunk is not JSON");
        json_offset_ = data_offset;
        parse_json(bytes_.data() + data_offset, chunk_length);
        first = false;
      } else if (chunk_type == kChunkBin && bin_ == nullptr) {
        bin_ = bytes_.data() + data_offset;
        bin_length_ = chunk_length;
        bin_offset_ = data_offset;
        bin_present_ = true;
      }  // other chunk types are skipped, as the specification asks
      offset = data_offset + chunk_length;
    }
    if (first) fail_at(kHeaderBytes, "truncated GLB: no JSON chunk");
  }

  void parse_json(const char* data, std::size_t length) {
    try {
      doc_ = json::parse(data, data + length);
    } catch (const json::parse_error& e) {
      fail_at(json_offset_ + (e.byte > 0 ? e.byte - 1 : 0), std::string("invalid JSON: ") + e.what());
    } catch (const json::exception& e) {  // e.g. a number too large for a double
      fail_json(std::string("invalid JSON: ") + e.what());
    }
  }

  // A required extension changes how the file must be read (Draco or meshopt compression leaves the
  // accessors without data); reading on regardless gives vertices at the origin, so refuse it by name.
  // Only extensions that touch nothing scanpaint reads (materials, textures, lights) are let through.
  void check_required_extensions() const {
    const json* required = optional_array(doc_, "extensionsRequired", "the document");
    if (required == nullptr) return;
    for (const json& entry : *required) {
      if (!entry.is_string()) fail_json("extensionsRequired holds a non-string entry");
      const std::string extension = entry.get<std::string>();
      const bool ignorable = extension.starts_with("KHR_materials_") || extension == "KHR_texture_transform" ||
                             extension == "KHR_texture_basisu" || extension == "EXT_texture_webp" ||
                             extension == "KHR_lights_punctual";
      if (!ignorable) {
        fail_json("the file requires the glTF extension " + extension + ", which scanpaint does not support" +
                  (extension == "KHR_draco_mesh_compression" || extension == "EXT_meshopt_compression"
                       ? " (decompress it first, e.g. with gltf-transform or Blender)"
                       : ""));
      }
    }
  }

  void read_units() {
    mesh_.units = LengthUnit::m;  // glTF's unit, unless the writer was scanpaint and said otherwise
    const auto asset = doc_.find("asset");
    if (asset == doc_.end() || !asset->is_object()) return;
    const auto extras = asset->find("extras");
    if (extras == asset->end() || !extras->is_object()) return;
    if (const auto shift = extras->find(kShiftExtra); shift != extras->end()) {
      if (!shift->is_array() || shift->size() != 3 ||
          !std::all_of(shift->begin(), shift->end(), [](const json& v) { return v.is_number(); })) {
        fail_json(std::string("asset.extras.") + kShiftExtra + " is not an array of 3 numbers");
      }
      mesh_.global_shift = Vec3d((*shift)[0].get<double>(), (*shift)[1].get<double>(), (*shift)[2].get<double>());
      if (!mesh_.global_shift.allFinite()) fail_json(std::string("asset.extras.") + kShiftExtra + " is not finite");
    }
    const auto units = extras->find(kUnitsExtra);
    if (units == extras->end()) return;
    if (!units->is_string()) fail_json(std::string("asset.extras.") + kUnitsExtra + " is not a string");
    try {
      mesh_.units = parse_length_unit(units->get<std::string>());
    } catch (const InvalidInput& e) {
      fail_json(e.what());
    }
  }

  const json* optional_array(const json& object, const char* key, const std::string& context) const {
    const auto it = object.find(key);
    if (it == object.end()) return nullptr;
    if (!it->is_array()) fail_json(context + ": '" + key + "' is not an array");
    return &*it;
  }

  const json& array_element(const char* key, std::uint64_t index, const std::string& context) const {
    const json* array = optional_array(doc_, key, "the document");
    if (array == nullptr || index >= array->size()) {
      fail_json(context + " refers to " + key + "[" + std::to_string(index) + "], which does not exist");
    }
    const json& element = (*array)[index];
    if (!element.is_object()) fail_json(std::string(key) + "[" + std::to_string(index) + "] is not an object");
    return element;
  }

  std::uint64_t get_uint(const json& object, const char* key, const std::string& context,
                         std::optional<std::uint64_t> fallback = std::nullopt) const {
    const auto it = object.find(key);
    if (it == object.end()) {
      if (fallback) return *fallback;
      fail_json(context + ": '" + key + "' is missing");
    }
    if (!it->is_number_unsigned()) fail_json(context + ": '" + key + "' is not a non-negative integer");
    return it->get<std::uint64_t>();
  }

  BufferView buffer_view(std::uint64_t index) {
    const std::string context = "bufferView " + std::to_string(index);
    const json& view = array_element("bufferViews", index, "an accessor");
    const std::uint64_t buffer_index = get_uint(view, "buffer", context);
    const json& buffer = array_element("buffers", buffer_index, context);
    const std::string buffer_context = "buffer " + std::to_string(buffer_index);
    if (buffer.contains("uri")) {
      fail_json(buffer_context + " refers to external data (a uri); only the GLB BIN chunk is supported");
    }
    if (buffer_index != 0) fail_json(buffer_context + " has no uri, which only buffer 0 (the BIN chunk) may omit");
    if (!bin_present_) fail_json("buffer 0 refers to the BIN chunk, but the file has none");
    const std::uint64_t buffer_length = get_uint(buffer, "byteLength", buffer_context);
    if (buffer_length > bin_length_) {
      fail_at(bin_offset_, "buffer 0 declares " + std::to_string(buffer_length) + " bytes but the BIN chunk has " +
                               std::to_string(bin_length_));
    }
    const std::uint64_t offset = get_uint(view, "byteOffset", context, 0);
    const std::uint64_t length = get_uint(view, "byteLength", context);
    if (offset > buffer_length || length > buffer_length - offset) {
      fail_at(bin_offset_ + std::min(offset, buffer_length),
              context + ": bytes [" + std::to_string(offset) + ", " + std::to_string(offset + length) +
                  ") lie outside buffer 0 (" + std::to_string(buffer_length) + " bytes)");
    }
    BufferView result;
    result.data = bin_ + offset;
    result.length = length;
    result.file_offset = bin_offset_ + offset;
    result.stride = get_uint(view, "byteStride", context, 0);
    if (result.stride != 0 && (result.stride < 4 || result.stride > 252)) {
      fail_json(context + ": byteStride " + std::to_string(result.stride) + " is outside 4..252");
    }
    return result;
  }

  Accessor accessor(std::uint64_t index) {
    const std::string context = "accessor " + std::to_string(index);
    const json& object = array_element("accessors", index, "a primitive");
    Accessor result;
    result.index = index;
    result.component_type = static_cast<int>(get_uint(object, "componentType", context));
    const auto type = object.find("type");
    if (type == object.end() || !type->is_string()) fail_json(context + ": 'type' is missing");
    result.components = component_count(type->get<std::string>());
    if (result.components == 0) fail_json(context + ": unknown type '" + type->get<std::string>() + "'");
    const std::size_t component_size = component_bytes(result.component_type);
    if (component_size == 0) {
      fail_json(context + ": unknown componentType " + std::to_string(result.component_type));
    }
    if (const auto normalized = object.find("normalized"); normalized != object.end()) {
      if (!normalized->is_boolean()) fail_json(context + ": 'normalized' is not a boolean");
      result.normalized = normalized->get<bool>();
    }
    if (object.contains("sparse")) fail_json(context + ": sparse accessors are not supported");
    const std::uint64_t count = get_uint(object, "count", context);
    const std::uint64_t accessor_offset = get_uint(object, "byteOffset", context, 0);
    const std::size_t element_size = component_size * result.components;
    if (!object.contains("bufferView")) {
      // All zeros by the specification, but in practice the data lives in an extension (Draco) or in a
      // sparse substitution: reading zeros would put every vertex at the origin.
      if (count == 0) return result;
      fail_json(context + ": has no bufferView (its data is sparse or held by an extension), which is not "
                          "supported");
    }
    const BufferView view = buffer_view(get_uint(object, "bufferView", context));
    result.stride = view.stride != 0 ? view.stride : element_size;
    if (result.stride < element_size) {
      fail_json(context + ": byteStride " + std::to_string(result.stride) + " is smaller than its " +
                std::to_string(element_size) + "-byte elements");
    }
    result.file_offset = view.file_offset + accessor_offset;
    // Every element must lie inside the view; compared so that nothing can overflow.
    const bool fits = count == 0 ? accessor_offset <= view.length
                                 : accessor_offset <= view.length && count - 1 <= view.length / result.stride &&
                                       element_size <= view.length - accessor_offset &&
                                       (count - 1) * result.stride <= view.length - accessor_offset - element_size;
    if (!fits) {
      fail_at(view.file_offset + std::min<std::uint64_t>(accessor_offset, view.length),
              context + ": " + std::to_string(count) + " elements of " + std::to_string(element_size) +
                  " bytes at stride " + std::to_string(result.stride) + " from byte " +
                  std::to_string(accessor_offset) + " run past the end of its bufferView (" +
                  std::to_string(view.length) + " bytes)");
    }
    result.data = view.data + accessor_offset;
    result.count = count;
    return result;
  }

  void require_format(const Accessor& a, const std::string& what, std::initializer_list<int> component_types,
                      std::initializer_list<std::size_t> component_counts) const {
    const bool type_ok = std::find(component_types.begin(), component_types.end(), a.component_type) !=
                         component_types.end();
    const bool count_ok = std::find(component_counts.begin(), component_counts.end(), a.components) !=
                          component_counts.end();
    if (!type_ok || !count_ok) {
      fail_json(what + " (accessor " + std::to_string(a.index) + ") has componentType " +
                std::to_string(a.component_type) + " with " + std::to_string(a.components) +
                " components, which is not supported");
    }
  }

  void require_count(const Accessor& a, std::size_t count, const std::string& what) const {
    if (a.count != count) {
      fail_json(what + " (accessor " + std::to_string(a.index) + ") has " + std::to_string(a.count) +
                " elements but POSITION has " + std::to_string(count));
    }
  }

  std::optional<Accessor> attribute(const json& attributes, const char* key, const std::string& context) {
    const auto it = attributes.find(key);
    if (it == attributes.end()) return std::nullopt;
    if (!it->is_number_unsigned()) fail_json(context + ": attribute " + key + " is not an accessor index");
    return accessor(it->get<std::uint64_t>());
  }

  void read_primitive(const json& primitive, const std::string& context) {
    if (!primitive.is_object()) fail_json(context + " is not an object");
    const auto attributes = primitive.find("attributes");
    if (attributes == primitive.end() || !attributes->is_object()) fail_json(context + " has no attributes");
    const int texture = primitive_texture(primitive, context);
    // Primitives with the very same attributes (one per material of a mesh, as scanpaint writes them) share
    // their vertices.
    const std::string key = attributes->dump();
    if (const auto shared = shared_bases_.find(key); shared != shared_bases_.end()) {
      read_faces(primitive, shared->second.first, shared->second.second, context);
      face_textures_.resize(mesh_.triangles.size(), texture);
      return;
    }
    const std::optional<Accessor> position = attribute(*attributes, "POSITION", context);
    if (!position) fail_json(context + " has no POSITION attribute");
    require_format(*position, context + " POSITION", {kFloat}, {3});
    const std::size_t base = mesh_.positions.size();
    const std::size_t count = position->count;
    if (count > std::numeric_limits<std::uint32_t>::max() - base) {
      fail_json(context + ": more than 2^32 vertices in total are not supported");
    }
    // Primitives may share accessors, but a file that expands to many times its size is an attack or junk.
    if (base + count > kMaxVerticesPerFileByte * bytes_.size()) {
      fail_json(context + ": " + std::to_string(base + count) + " vertices in total from a " +
                std::to_string(bytes_.size()) + "-byte file is absurd");
    }
    read_positions(*position);
    read_normals(attribute(*attributes, "NORMAL", context), base, context);
    read_colors(attribute(*attributes, "COLOR_0", context), base, context);
    read_materials(attribute(*attributes, kMaterialAttribute, context), base, context);
    read_texcoords(attribute(*attributes, "TEXCOORD_0", context), base, context);
    read_faces(primitive, base, count, context);
    face_textures_.resize(mesh_.triangles.size(), texture);
    shared_bases_.emplace(key, std::pair<std::size_t, std::size_t>{base, count});
  }

  void read_texcoords(const std::optional<Accessor>& a, std::size_t base, const std::string& context) {
    const std::size_t count = mesh_.positions.size() - base;
    if (!a) {
      if (!mesh_.uvs.empty()) grow(mesh_.uvs, base + count, Vec2f(Vec2f::Zero()));
      return;
    }
    require_format(*a, context + " TEXCOORD_0", {kFloat, kUnsignedByte, kUnsignedShort}, {2});
    if (a->component_type != kFloat && !a->normalized) fail_json(context + " TEXCOORD_0 is an integer type but not normalized");
    require_count(*a, count, context + " TEXCOORD_0");
    grow(mesh_.uvs, base, Vec2f(Vec2f::Zero()));
    grow(mesh_.uvs, base + count, Vec2f(Vec2f::Zero()));
    for (std::size_t i = 0; i < count; ++i) {
      Vec2f uv;
      if (a->component_type == kFloat && a->data != nullptr) {
        std::memcpy(uv.data(), a->element(i), 8);
      } else {
        uv = Vec2f(static_cast<float>(a->component(i, 0)), static_cast<float>(a->component(i, 1)));
      }
      if (!uv.allFinite()) fail_at(a->element_offset(i), "non-finite TEXCOORD_0 at vertex " + std::to_string(i));
      mesh_.uvs[base + i] = uv;
    }
  }

  // The texture index of the primitive's baseColorTexture image (loaded on first use), or -1 for none.
  int primitive_texture(const json& primitive, const std::string& context) {
    if (!primitive.contains("material")) return -1;
    const std::uint64_t material_index = get_uint(primitive, "material", context);
    const json& material = array_element("materials", material_index, context);
    const auto pbr = material.find("pbrMetallicRoughness");
    if (pbr == material.end() || !pbr->is_object()) return -1;
    const auto base_color = pbr->find("baseColorTexture");
    if (base_color == pbr->end()) return -1;
    if (!base_color->is_object()) fail_json("material " + std::to_string(material_index) + ": baseColorTexture is not an object");
    const std::string material_context = "material " + std::to_string(material_index) + " baseColorTexture";
    const std::uint64_t texture_index = get_uint(*base_color, "index", material_context);
    if (get_uint(*base_color, "texCoord", material_context, 0) != 0)
      texture_io::warn(options_, name_.string() + ": " + material_context +
                                     " uses a texture coordinate set other than TEXCOORD_0; TEXCOORD_0 is used");
    const json& texture = array_element("textures", texture_index, material_context);
    const std::string texture_context = "texture " + std::to_string(texture_index);
    if (!texture.contains("source")) {
      texture_io::warn(options_, name_.string() + ": " + texture_context + " has no source image (an extension's only?)");
      return -1;
    }
    const std::uint64_t image_index = get_uint(texture, "source", texture_context);
    if (const auto known = image_textures_.find(image_index); known != image_textures_.end()) return known->second;
    const json& image = array_element("images", image_index, texture_context);
    const std::string image_context = "image " + std::to_string(image_index);
    std::string image_name = "image" + std::to_string(image_index);
    if (const auto n = image.find("name"); n != image.end() && n->is_string()) image_name = n->get<std::string>();
    std::optional<Texture> loaded;
    if (image.contains("bufferView")) {
      const BufferView view = buffer_view(get_uint(image, "bufferView", image_context));
      try {
        loaded = texture_io::decode_texture(std::span<const char>(view.data, view.length), image_name,
                                            name_.string() + " " + image_context + " at byte " +
                                                std::to_string(view.file_offset));
      } catch (const IoError& e) {
        texture_io::warn(options_, std::string("texture left out: ") + e.what());
      }
    } else if (const auto uri = image.find("uri"); uri != image.end() && uri->is_string()) {
      const std::string file = uri->get<std::string>();
      if (file.starts_with("data:")) {
        texture_io::warn(options_, name_.string() + ": " + image_context + " is a data URI, which is not read");
      } else {
        image_name = file;
        loaded = texture_io::load_texture(file, options_, name_);
      }
    } else {
      fail_json(image_context + " has neither a bufferView nor a uri");
    }
    const int index = static_cast<int>(loaded_textures_.size());
    if (loaded) {
      loaded_textures_.push_back(texture_io::flipped_rows(*loaded));
    } else {
      loaded_textures_.emplace_back(std::nullopt);
    }
    loaded_names_.push_back(image_name);
    image_textures_.emplace(image_index, index);
    return index;
  }

  void finish_textures() {
    if (mesh_.uvs.empty()) {
      return;
    }
    grow(mesh_.uvs, mesh_.positions.size(), Vec2f(Vec2f::Zero()));
    if (mesh_.triangles.empty()) {
      mesh_.uvs.clear();
      return;
    }
    mesh_.uv_triangles = mesh_.triangles;
    const bool any = std::any_of(loaded_textures_.begin(), loaded_textures_.end(),
                                 [](const std::optional<Texture>& t) { return t.has_value(); });
    if (!any) return;
    if (loaded_textures_.size() >= std::numeric_limits<std::uint16_t>::max())
      fail_json("more than 65534 textures");
    int untextured = -1;
    for (std::size_t t = 0; t < loaded_textures_.size(); ++t)
      mesh_.textures.push_back(loaded_textures_[t] ? std::move(*loaded_textures_[t])
                                                   : texture_io::flat_color_texture(loaded_names_[t]));
    for (int& t : face_textures_) {
      if (t < 0) {
        if (untextured < 0) {
          untextured = static_cast<int>(mesh_.textures.size());
          mesh_.textures.push_back(texture_io::flat_color_texture(""));
        }
        t = untextured;
      }
    }
    if (mesh_.textures.size() > 1) mesh_.face_textures.assign(face_textures_.begin(), face_textures_.end());
  }

  // scanpaint's own files: the copies of seam vertices (after the first scanpaint_vertex_count vertices)
  // go back to their originals, keeping their texture coordinates by corner.
  void rejoin_seam_copies() {
    const auto asset = doc_.find("asset");
    if (asset == doc_.end() || !asset->is_object()) return;
    const auto extras = asset->find("extras");
    if (extras == asset->end() || !extras->is_object() || !extras->contains(kVertexCountExtra)) return;
    const std::uint64_t kept = get_uint(*extras, kVertexCountExtra, "asset.extras");
    const std::size_t total = mesh_.positions.size();
    if (kept > total) fail_json(std::string("asset.extras.") + kVertexCountExtra + " exceeds the vertex count");
    if (kept == total) return;
    const Accessor sources = accessor(get_uint(*extras, kSourceVerticesExtra, "asset.extras"));
    require_format(sources, std::string("asset.extras.") + kSourceVerticesExtra, {kUnsignedInt}, {1});
    if (sources.count != total - kept || sources.data == nullptr)
      fail_json(std::string("asset.extras.") + kSourceVerticesExtra + " has " + std::to_string(sources.count) +
                " entries for " + std::to_string(total - kept) + " copied vertices");
    std::vector<std::uint32_t> original(total - kept);
    for (std::size_t i = 0; i < original.size(); ++i) {
      original[i] = sources.index_value(i);
      if (original[i] >= kept) fail_at(sources.element_offset(i), "a seam copy's source vertex is out of range");
    }
    for (Triangle& t : mesh_.triangles)
      for (std::uint32_t& v : t)
        if (v >= kept) v = original[v - kept];
    mesh_.positions.resize(kept);
    if (!mesh_.normals.empty()) mesh_.normals.resize(kept);
    if (!mesh_.colors.empty()) mesh_.colors.resize(kept);
    if (!mesh_.materials.empty()) mesh_.materials.resize(kept);
  }

  void read_positions(const Accessor& a) {
    const std::size_t base = mesh_.positions.size();
    grow(mesh_.positions, base + a.count, Vec3f(Vec3f::Zero()));
    if (a.data == nullptr || a.count == 0) return;
    if (a.stride == sizeof(Vec3f)) {
      std::memcpy(static_cast<void*>(mesh_.positions.data() + base), a.data, a.count * sizeof(Vec3f));
    } else {
      for (std::size_t i = 0; i < a.count; ++i) std::memcpy(mesh_.positions[base + i].data(), a.element(i), 12);
    }
    for (std::size_t i = 0; i < a.count; ++i) {
      if (!mesh_.positions[base + i].allFinite()) {
        fail_at(a.element_offset(i), "non-finite POSITION at vertex " + std::to_string(i) + " of accessor " +
                                         std::to_string(a.index));
      }
    }
  }

  void read_normals(const std::optional<Accessor>& a, std::size_t base, const std::string& context) {
    if (!a) {
      normals_complete_ = false;
      return;
    }
    require_format(*a, context + " NORMAL", {kFloat, kByte, kShort}, {3});
    require_count(*a, mesh_.positions.size() - base, context + " NORMAL");
    if (!normals_complete_) return;
    if (a->component_type == kFloat && a->data != nullptr) {
      const std::size_t first = mesh_.normals.size();
      grow(mesh_.normals, first + a->count, Vec3f(Vec3f::Zero()));
      for (std::size_t i = 0; i < a->count; ++i) std::memcpy(mesh_.normals[first + i].data(), a->element(i), 12);
      for (std::size_t i = 0; i < a->count; ++i) {
        if (!mesh_.normals[first + i].allFinite()) {
          fail_at(a->element_offset(i), "non-finite NORMAL at vertex " + std::to_string(i) + " of accessor " +
                                            std::to_string(a->index));
        }
      }
      return;
    }
    mesh_.normals.reserve(mesh_.positions.size());
    for (std::size_t i = 0; i < a->count; ++i) {
      Vec3f n(static_cast<float>(a->component(i, 0)), static_cast<float>(a->component(i, 1)),
              static_cast<float>(a->component(i, 2)));
      if (!n.allFinite()) {
        fail_at(a->element_offset(i), "non-finite NORMAL at vertex " + std::to_string(i) + " of accessor " +
                                          std::to_string(a->index));
      }
      mesh_.normals.push_back(n);
    }
  }

  void read_colors(const std::optional<Accessor>& a, std::size_t base, const std::string& context) {
    const std::size_t count = mesh_.positions.size() - base;
    if (!a) {
      if (!mesh_.colors.empty()) grow(mesh_.colors, base + count, kDefaultColor);
      return;
    }
    require_format(*a, context + " COLOR_0", {kFloat, kUnsignedByte, kUnsignedShort}, {3, 4});
    if (a->component_type != kFloat && !a->normalized) {
      fail_json(context + " COLOR_0 is an integer type but not normalized");
    }
    require_count(*a, count, context + " COLOR_0");
    grow(mesh_.colors, base, kDefaultColor);
    if (a->component_type == kUnsignedByte && a->components == 4 && a->data != nullptr) {
      grow(mesh_.colors, base + count, kDefaultColor);
      for (std::size_t i = 0; i < count; ++i) std::memcpy(&mesh_.colors[base + i], a->element(i), 4);
      return;
    }
    mesh_.colors.reserve(base + count);
    for (std::size_t i = 0; i < count; ++i) {
      std::array<std::uint8_t, 4> rgba = {255, 255, 255, 255};
      for (std::size_t c = 0; c < a->components; ++c) {
        if (a->component_type == kUnsignedByte && a->data != nullptr) {
          rgba[c] = load<std::uint8_t>(a->element(i) + c);  // exact, no round trip through a double
          continue;
        }
        const double value = a->component(i, c);
        if (!std::isfinite(value)) {
          fail_at(a->element_offset(i), "non-finite COLOR_0 at vertex " + std::to_string(i));
        }
        rgba[c] = static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0, 1.0) * 255.0));
      }
      mesh_.colors.push_back({rgba[0], rgba[1], rgba[2], rgba[3]});
    }
  }

  void read_materials(const std::optional<Accessor>& a, std::size_t base, const std::string& context) {
    const std::size_t count = mesh_.positions.size() - base;
    if (!a) {
      if (!mesh_.materials.empty()) grow(mesh_.materials, base + count, kDefaultMaterial);
      return;
    }
    require_format(*a, context + " " + kMaterialAttribute, {kUnsignedByte}, {2});
    require_count(*a, count, context + " " + kMaterialAttribute);
    grow(mesh_.materials, base, kDefaultMaterial);
    grow(mesh_.materials, base + count, Material{0, 0});  // an accessor without a bufferView is all zeros
    if (a->data == nullptr) return;
    for (std::size_t i = 0; i < count; ++i) {
      mesh_.materials[base + i] = {load<std::uint8_t>(a->element(i)), load<std::uint8_t>(a->element(i) + 1)};
    }
  }

  // Calls visit(i, index) for every corner i of the primitive, each index checked against vertex_count.
  template <class Visit>
  void for_each_corner(const std::optional<Accessor>& indices, std::size_t vertex_count, const std::string& context,
                       Visit&& visit) const {
    if (!indices) {
      for (std::size_t i = 0; i < vertex_count; ++i) visit(i, static_cast<std::uint32_t>(i));
      return;
    }
    const auto check = [&](std::size_t i, std::uint32_t index) {
      if (index >= vertex_count) {
        fail_at(indices->data == nullptr ? json_offset_ : indices->element_offset(i),
                context + ": index " + std::to_string(index) + " out of range (" + std::to_string(vertex_count) +
                    " vertices)");
      }
    };
    const Accessor& a = *indices;
    if (a.data == nullptr) {
      for (std::size_t i = 0; i < a.count; ++i) {
        check(i, 0);
        visit(i, 0u);
      }
      return;
    }
    // One loop per index type, so the inner loop has no type dispatch.
    const auto run = [&]<class T>(T) {
      for (std::size_t i = 0; i < a.count; ++i) {
        const std::uint32_t index = load<T>(a.element(i));
        check(i, index);
        visit(i, index);
      }
    };
    if (a.component_type == kUnsignedByte) {
      run(std::uint8_t{});
    } else if (a.component_type == kUnsignedShort) {
      run(std::uint16_t{});
    } else {
      run(std::uint32_t{});
    }
  }

  void read_faces(const json& primitive, std::size_t base, std::size_t vertex_count, const std::string& context) {
    const std::uint64_t mode = get_uint(primitive, "mode", context, kModeTriangles);
    if (mode > kModeTriangleFan) fail_json(context + ": unknown mode " + std::to_string(mode));
    if (mode < kModeTriangles) return;  // points and lines: the vertices are kept, there are no faces

    std::optional<Accessor> indices;
    if (primitive.contains("indices")) {
      indices = accessor(get_uint(primitive, "indices", context));
      require_format(*indices, context + " indices", {kUnsignedByte, kUnsignedShort, kUnsignedInt}, {1});
    }
    const std::size_t corner_count = indices ? indices->count : vertex_count;
    if (mesh_.triangles.size() + corner_count > kMaxVerticesPerFileByte * bytes_.size()) {
      fail_json(context + ": " + std::to_string(corner_count) + " more corners after " +
                std::to_string(mesh_.triangles.size()) + " triangles from a " + std::to_string(bytes_.size()) +
                "-byte file is absurd");
    }
    const auto offset = static_cast<std::uint32_t>(base);
    if (mode == kModeTriangles) {
      if (corner_count % 3 != 0) {
        fail_json(context + ": TRIANGLES with " + std::to_string(corner_count) + " corners (not a multiple of 3)");
      }
      const std::size_t first = mesh_.triangles.size();
      grow(mesh_.triangles, first + corner_count / 3, Triangle{});
      Triangle* out = mesh_.triangles.data() + first;
      for_each_corner(indices, vertex_count, context,
                      [&](std::size_t i, std::uint32_t index) { out[i / 3][i % 3] = offset + index; });
      return;
    }
    std::vector<std::uint32_t> corners(corner_count);
    for_each_corner(indices, vertex_count, context,
                    [&](std::size_t i, std::uint32_t index) { corners[i] = offset + index; });
    if (corner_count < 3) return;
    mesh_.triangles.reserve(mesh_.triangles.size() + corner_count - 2);
    for (std::size_t i = 0; i + 2 < corner_count; ++i) {
      if (mode == kModeTriangleFan) {
        mesh_.triangles.push_back({corners[0], corners[i + 1], corners[i + 2]});
      } else if (i % 2 == 0) {
        mesh_.triangles.push_back({corners[i], corners[i + 1], corners[i + 2]});
      } else {
        // Every other triangle of a strip is flipped to keep a consistent winding.
        mesh_.triangles.push_back({corners[i + 1], corners[i], corners[i + 2]});
      }
    }
  }

  std::span<const char> bytes_;
  const std::filesystem::path& name_;
  const ReadOptions& options_;
  json doc_;
  std::uint64_t json_offset_ = kHeaderBytes + kChunkHeaderBytes;
  const char* bin_ = nullptr;
  std::size_t bin_length_ = 0;
  std::uint64_t bin_offset_ = 0;
  bool bin_present_ = false;
  bool normals_complete_ = true;
  Mesh mesh_;
  std::map<std::string, std::pair<std::size_t, std::size_t>> shared_bases_;  // attributes -> (base, count)
  std::vector<int> face_textures_;                                           // per face, -1: none
  std::map<std::uint64_t, int> image_textures_;                              // glTF image -> loaded index
  std::vector<std::optional<Texture>> loaded_textures_;
  std::vector<std::string> loaded_names_;
};

struct ViewLayout {
  std::size_t offset = 0;
  std::size_t length = 0;
};

}  // namespace

Mesh read_glb(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options) {
  try {
    return GlbReader(bytes, name, options).read();
  } catch (const json::exception& e) {
    // The reader checks types before every access; this keeps any case it missed an IoError.
    throw IoError(name, std::string("malformed glTF JSON: ") + e.what(), {{}, kHeaderBytes + kChunkHeaderBytes});
  }
}

namespace {

// The vertices as glTF sees them: the mesh's own, then one copy per extra texture coordinate of a seam
// vertex, with the faces renumbered onto them.
struct GlbVertices {
  std::vector<std::uint32_t> copies;  // source vertex of each copy
  std::vector<Vec2f> uvs;             // per glTF vertex
  std::vector<Triangle> triangles;    // renumbered; empty when the mesh has no UVs
};

GlbVertices split_seams(const Mesh& mesh) {
  GlbVertices out;
  if (!mesh.has_uvs()) return out;
  const std::size_t n = mesh.vertex_count();
  out.uvs.assign(n, Vec2f::Zero());
  std::vector<bool> assigned(n, false);
  // Copies of vertex v beyond the first, found through a short per-vertex chain (seams have few).
  std::vector<std::uint32_t> next_copy;  // per copy: the next copy of the same vertex, or UINT32_MAX
  std::vector<std::uint32_t> first_copy(n, std::numeric_limits<std::uint32_t>::max());
  const auto same = texture_io::same_uv;
  out.triangles.resize(mesh.face_count());
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[f][k];
      const Vec2f uv = mesh.uvs[mesh.uv_triangles[f][k]];
      std::uint32_t slot = v;
      if (!assigned[v]) {
        assigned[v] = true;
        out.uvs[v] = uv;
      } else if (!same(out.uvs[v], uv)) {
        std::uint32_t c = first_copy[v];
        std::uint32_t last = std::numeric_limits<std::uint32_t>::max();
        while (c != std::numeric_limits<std::uint32_t>::max() && !same(out.uvs[n + c], uv)) {
          last = c;
          c = next_copy[c];
        }
        if (c == std::numeric_limits<std::uint32_t>::max()) {
          c = static_cast<std::uint32_t>(out.copies.size());
          out.copies.push_back(v);
          next_copy.push_back(std::numeric_limits<std::uint32_t>::max());
          out.uvs.push_back(uv);
          if (last == std::numeric_limits<std::uint32_t>::max()) {
            first_copy[v] = c;
          } else {
            next_copy[last] = c;
          }
        }
        slot = static_cast<std::uint32_t>(n + c);
      }
      out.triangles[f][k] = slot;
    }
  }
  if (n + out.copies.size() > std::numeric_limits<std::uint32_t>::max())
    throw InvalidInput("the mesh's seams need more than 2^32 glTF vertices");
  return out;
}

// Writes array[0..n) then array[copies[i]] for each copy.
template <class T>
void write_with_copies(ByteSink& sink, const std::vector<T>& array, const std::vector<std::uint32_t>& copies) {
  sink.write(array.data(), array.size() * sizeof(T));
  std::vector<T> gathered;
  gathered.reserve(copies.size());
  for (std::uint32_t v : copies) gathered.push_back(array[v]);
  if (!gathered.empty()) sink.write(gathered.data(), gathered.size() * sizeof(T));
}

}  // namespace

void write_glb(const Mesh& mesh, ByteSink& sink, const WriteOptions& options) {
  mesh.validate();
  const bool write_normals = options.normals && mesh.has_normals();
  const GlbVertices split = split_seams(mesh);
  const std::size_t n = mesh.vertex_count() + split.copies.size();
  const std::vector<Triangle>& triangles = mesh.has_uvs() ? split.triangles : mesh.triangles;
  const bool textured = mesh.has_uvs() && mesh.has_textures();
  std::vector<std::vector<char>> pngs;
  if (textured) {
    for (const Texture& texture : mesh.textures) pngs.push_back(texture_io::encode_png(texture_io::flipped_rows(texture)));
  }

  json doc;
  json asset_extras;
  asset_extras[kUnitsExtra] = std::string(to_string(mesh.units));
  const bool shifted = mesh.global_shift != Vec3d::Zero();
  if (shifted) asset_extras[kShiftExtra] = {mesh.global_shift.x(), mesh.global_shift.y(), mesh.global_shift.z()};
  doc["scene"] = 0;

  std::size_t bin_length = 0;
  ViewLayout positions, normals, colors, materials, texcoords, indices, sources;
  std::vector<ViewLayout> images(pngs.size());
  if (n > 0) {
    json buffer_views = json::array();
    json accessors = json::array();
    json attributes = json::object();
    const auto add_view = [&](ViewLayout& layout, std::size_t length, int target, std::size_t stride) {
      layout = {bin_length, length};
      json view = {{"buffer", 0}, {"byteOffset", bin_length}, {"byteLength", length}};
      if (target != 0) view["target"] = target;
      if (stride != 0) view["byteStride"] = stride;
      buffer_views.push_back(std::move(view));
      bin_length += padded4(length);
      return buffer_views.size() - 1;
    };
    const auto add_accessor = [&](std::size_t view, int component_type, std::size_t count, const char* type,
                                  bool normalized) {
      json accessor = {{"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}};
      if (normalized) accessor["normalized"] = true;
      accessors.push_back(std::move(accessor));
      return accessors.size() - 1;
    };

    const Aabb box = bounds(mesh);
    attributes["POSITION"] =
        add_accessor(add_view(positions, n * sizeof(Vec3f), kArrayBuffer, 0), kFloat, n, "VEC3", false);
    accessors.back()["min"] = {box.min.x(), box.min.y(), box.min.z()};
    accessors.back()["max"] = {box.max.x(), box.max.y(), box.max.z()};
    if (write_normals) {
      attributes["NORMAL"] =
          add_accessor(add_view(normals, n * sizeof(Vec3f), kArrayBuffer, 0), kFloat, n, "VEC3", false);
    }
    if (mesh.has_colors()) {
      attributes["COLOR_0"] =
          add_accessor(add_view(colors, n * sizeof(Rgba8), kArrayBuffer, 0), kUnsignedByte, n, "VEC4", true);
    }
    if (mesh.has_materials()) {
      // Vertex attributes must be 4-byte aligned, so the two bytes sit at a stride of 4.
      attributes[kMaterialAttribute] =
          add_accessor(add_view(materials, n * 4, kArrayBuffer, 4), kUnsignedByte, n, "VEC2", true);
    }
    if (mesh.has_uvs()) {
      attributes["TEXCOORD_0"] =
          add_accessor(add_view(texcoords, n * sizeof(Vec2f), kArrayBuffer, 0), kFloat, n, "VEC2", false);
    }
    json primitives = json::array();
    if (!triangles.empty()) {
      const std::size_t view = add_view(indices, triangles.size() * sizeof(Triangle), kElementArrayBuffer, 0);
      // One primitive per run of faces with the same texture, so the face order is kept.
      std::size_t first = 0;
      while (first < triangles.size()) {
        std::size_t last = first + 1;
        const std::size_t texture = textured ? mesh.face_texture(first) : 0;
        while (textured && last < triangles.size() && mesh.face_texture(last) == texture) ++last;
        if (!textured) last = triangles.size();
        json primitive = {{"attributes", attributes}, {"mode", kModeTriangles}};
        primitive["indices"] = add_accessor(view, kUnsignedInt, (last - first) * 3, "SCALAR", false);
        accessors.back()["byteOffset"] = first * sizeof(Triangle);
        if (textured) primitive["material"] = texture;
        primitives.push_back(std::move(primitive));
        first = last;
      }
    } else {
      primitives.push_back({{"attributes", attributes}, {"mode", kModePoints}});  // keeps a point cloud's vertices
    }
    if (!split.copies.empty()) {
      asset_extras[kVertexCountExtra] = mesh.vertex_count();
      asset_extras[kSourceVerticesExtra] = add_accessor(
          add_view(sources, split.copies.size() * 4, 0, 0), kUnsignedInt, split.copies.size(), "SCALAR", false);
    }
    if (textured) {
      json gltf_materials = json::array(), gltf_textures = json::array(), gltf_images = json::array();
      for (std::size_t t = 0; t < pngs.size(); ++t) {
        gltf_materials.push_back({{"name", "scanpaint texture " + std::to_string(t)},
                                  {"pbrMetallicRoughness",
                                   {{"baseColorTexture", {{"index", t}}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}});
        gltf_textures.push_back({{"source", t}, {"sampler", 0}});
        json image = {{"bufferView", add_view(images[t], pngs[t].size(), 0, 0)}, {"mimeType", "image/png"}};
        if (!mesh.textures[t].name.empty()) image["name"] = mesh.textures[t].name;
        gltf_images.push_back(std::move(image));
      }
      doc["materials"] = std::move(gltf_materials);
      doc["textures"] = std::move(gltf_textures);
      doc["images"] = std::move(gltf_images);
      // Linear filtering with mipmaps, repeating: 9729 LINEAR, 9987 LINEAR_MIPMAP_LINEAR, 10497 REPEAT.
      doc["samplers"] = json::array({{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 10497}}});
    }
    json gltf_mesh, node, scene, buffer;
    gltf_mesh["primitives"] = std::move(primitives);
    node["mesh"] = 0;
    if (shifted) node["translation"] = {mesh.global_shift.x(), mesh.global_shift.y(), mesh.global_shift.z()};
    scene["nodes"] = json::array({0});
    buffer["byteLength"] = bin_length;
    doc["meshes"] = json::array({gltf_mesh});
    doc["nodes"] = json::array({node});
    doc["scenes"] = json::array({scene});
    doc["buffers"] = json::array({buffer});
    doc["bufferViews"] = std::move(buffer_views);
    doc["accessors"] = std::move(accessors);
  } else {
    doc["scenes"] = json::array({json::object()});
  }
  doc["asset"] = {{"version", "2.0"}, {"generator", "scanpaint"}, {"extras", asset_extras}};

  std::string json_text = doc.dump();
  json_text.resize(padded4(json_text.size()), ' ');
  const std::uint64_t total = kHeaderBytes + kChunkHeaderBytes + json_text.size() +
                              (bin_length > 0 ? kChunkHeaderBytes + bin_length : 0);
  if (total > std::numeric_limits<std::uint32_t>::max()) {
    throw InvalidInput("the mesh needs " + std::to_string(total) + " bytes as GLB, beyond the format's 4 GiB limit");
  }

  std::string head;
  append_u32(head, kMagic);
  append_u32(head, 2);
  append_u32(head, static_cast<std::uint32_t>(total));
  append_u32(head, static_cast<std::uint32_t>(json_text.size()));
  append_u32(head, kChunkJson);
  sink.write(head);
  sink.write(json_text);
  if (bin_length == 0) return;

  std::string bin_head;
  append_u32(bin_head, static_cast<std::uint32_t>(bin_length));
  append_u32(bin_head, kChunkBin);
  sink.write(bin_head);
  // Every attribute and index view's length is a multiple of 4, so they follow each other without
  // padding; the PNG views are padded.
  write_with_copies(sink, mesh.positions, split.copies);
  report(options.progress, "writing GLB", 0.3);
  if (write_normals) write_with_copies(sink, mesh.normals, split.copies);
  if (mesh.has_colors()) write_with_copies(sink, mesh.colors, split.copies);
  if (mesh.has_materials()) {
    std::vector<std::uint8_t> chunk;
    constexpr std::size_t kChunkVertices = std::size_t{1} << 16;
    const std::size_t own = mesh.vertex_count();
    for (std::size_t first = 0; first < n; first += kChunkVertices) {
      const std::size_t last = std::min(n, first + kChunkVertices);
      chunk.assign((last - first) * 4, 0);
      for (std::size_t i = first; i < last; ++i) {
        const Material& m = mesh.materials[i < own ? i : split.copies[i - own]];
        chunk[(i - first) * 4] = m.specular;
        chunk[(i - first) * 4 + 1] = m.shininess;
      }
      sink.write(chunk.data(), chunk.size());
    }
  }
  if (mesh.has_uvs()) sink.write(split.uvs.data(), split.uvs.size() * sizeof(Vec2f));
  report(options.progress, "writing GLB", 0.6);
  if (!triangles.empty()) sink.write(triangles.data(), indices.length);
  if (!split.copies.empty()) sink.write(split.copies.data(), sources.length);
  for (std::size_t t = 0; t < pngs.size(); ++t) {
    sink.write(pngs[t].data(), pngs[t].size());
    static constexpr char kZeros[4] = {0, 0, 0, 0};
    if (padded4(pngs[t].size()) != pngs[t].size()) sink.write(kZeros, padded4(pngs[t].size()) - pngs[t].size());
  }
  report(options.progress, "writing GLB", 1.0);
}

}  // namespace scanpaint::io
