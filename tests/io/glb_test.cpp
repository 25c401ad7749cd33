#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "expect_io_error.h"
#include "io/formats.h"
#include "io/mesh_io.h"
#include "support/test_meshes.h"

namespace scanpaint::io {
namespace {

using nlohmann::json;

std::vector<char> write(const Mesh& mesh, const WriteOptions& options = {}) {
  MemorySink sink;
  write_glb(mesh, sink, options);
  return sink.bytes();
}

Mesh parse(const std::vector<char>& bytes, const std::filesystem::path& name = "test.glb") {
  return read_glb(std::span(bytes.data(), bytes.size()), name);
}

std::uint32_t u32(const std::vector<char>& bytes, std::size_t offset) {
  std::uint32_t value;
  std::memcpy(&value, bytes.data() + offset, 4);
  return value;
}

// The JSON and BIN chunks of a GLB, and the inverse, so tests can edit either and reassemble a file.
struct Glb {
  json doc;
  std::string bin;
};

Glb split(const std::vector<char>& bytes) {
  const std::uint32_t json_length = u32(bytes, 12);
  Glb glb;
  glb.doc = json::parse(bytes.begin() + 20, bytes.begin() + 20 + json_length);
  const std::size_t bin_chunk = 20 + json_length;
  if (bin_chunk < bytes.size()) glb.bin.assign(bytes.data() + bin_chunk + 8, u32(bytes, bin_chunk));
  return glb;
}

void append_u32(std::vector<char>& out, std::uint32_t value) {
  const char* p = reinterpret_cast<const char*>(&value);
  out.insert(out.end(), p, p + 4);
}

std::vector<char> assemble(const Glb& glb) {
  std::string text = glb.doc.dump();
  text.resize((text.size() + 3) / 4 * 4, ' ');
  std::string bin = glb.bin;
  bin.resize((bin.size() + 3) / 4 * 4, '\0');
  std::vector<char> out;
  append_u32(out, 0x46546C67);
  append_u32(out, 2);
  append_u32(out, static_cast<std::uint32_t>(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  append_u32(out, static_cast<std::uint32_t>(text.size()));
  append_u32(out, 0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {
    append_u32(out, static_cast<std::uint32_t>(bin.size()));
    append_u32(out, 0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

// Byte offset in the file of the start of the BIN chunk's data.
std::size_t bin_data_offset(const std::vector<char>& bytes) { return 20 + u32(bytes, 12) + 8; }

Mesh painted_sphere() {
  Mesh m = test::icosphere(3);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> jitter(-1e-3f, 1e-3f);
  for (auto& p : m.positions) p += Vec3f(jitter(rng), jitter(rng), jitter(rng));
  m.positions.push_back({5, 5, 5});  // unreferenced, must stay last
  compute_vertex_normals(m);
  test::randomize_colors(m, 17);
  m.materials.resize(m.vertex_count());
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    m.materials[i] = {static_cast<std::uint8_t>(i * 7), static_cast<std::uint8_t>(255 - i % 256)};
  }
  m.units = LengthUnit::mm;
  return m;
}

void expect_bitwise_equal(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3f)), 0);
}

TEST(Glb, RoundTripKeepsEverythingExactly) {
  const Mesh m = painted_sphere();
  const Mesh back = parse(write(m));
  expect_bitwise_equal(back.positions, m.positions);
  expect_bitwise_equal(back.normals, m.normals);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_EQ(back.colors, m.colors);
  EXPECT_EQ(back.materials, m.materials);
  EXPECT_EQ(back.units, LengthUnit::mm);
}

TEST(Glb, RoundTripOfOptionalParts) {
  Mesh m = test::two_components();
  Mesh back = parse(write(m));
  expect_bitwise_equal(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_FALSE(back.has_normals() || back.has_colors() || back.has_materials());

  compute_vertex_normals(m);
  EXPECT_FALSE(parse(write(m, WriteOptions{.normals = false})).has_normals());

  Mesh points;
  points.positions = {{1, 2, 3}, {-4, 5, 6}};
  back = parse(write(points));
  expect_bitwise_equal(back.positions, points.positions);
  EXPECT_EQ(back.face_count(), 0u);

  back = parse(write(Mesh{}));
  EXPECT_EQ(back.vertex_count(), 0u);
}

TEST(Glb, WritesTheDocumentedLayout) {
  const Mesh m = painted_sphere();
  const std::vector<char> bytes = write(m);
  EXPECT_EQ(u32(bytes, 8), bytes.size());
  EXPECT_EQ(bytes.size() % 4, 0u);
  const Glb glb = split(bytes);
  const json& primitive = glb.doc["meshes"][0]["primitives"][0];
  EXPECT_EQ(primitive["mode"], 4);
  const json& accessors = glb.doc["accessors"];
  const json& color = accessors[primitive["attributes"]["COLOR_0"].get<int>()];
  EXPECT_EQ(color["componentType"], 5121);
  EXPECT_EQ(color["type"], "VEC4");
  EXPECT_EQ(color["normalized"], true);
  const json& material = accessors[primitive["attributes"]["_SCANPAINT_MATERIAL"].get<int>()];
  EXPECT_EQ(material["type"], "VEC2");
  EXPECT_EQ(glb.doc["bufferViews"][material["bufferView"].get<int>()]["byteStride"], 4);
  EXPECT_EQ(accessors[primitive["indices"].get<int>()]["componentType"], 5125);
  const json& position = accessors[primitive["attributes"]["POSITION"].get<int>()];
  const Aabb box = bounds(m);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(position["min"][k].get<float>(), box.min[k]);
    EXPECT_EQ(position["max"][k].get<float>(), box.max[k]);
  }
}

// A second implementation reads our output.
TEST(Glb, TinyGltfReadsWhatWeWrite) {
  const Mesh m = painted_sphere();
  const std::vector<char> bytes = write(m);
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error, warning;
  const auto* data_bytes = reinterpret_cast<const unsigned char*>(bytes.data());
  ASSERT_TRUE(loader.LoadBinaryFromMemory(&model, &error, &warning, data_bytes, static_cast<unsigned>(bytes.size())))
      << error;
  ASSERT_EQ(model.meshes.size(), 1u);
  const tinygltf::Primitive& primitive = model.meshes[0].primitives[0];
  const tinygltf::Accessor& position = model.accessors[primitive.attributes.at("POSITION")];
  ASSERT_EQ(position.count, m.vertex_count());
  const tinygltf::BufferView& view = model.bufferViews[position.bufferView];
  const unsigned char* data = model.buffers[view.buffer].data.data() + view.byteOffset + position.byteOffset;
  EXPECT_EQ(std::memcmp(data, m.positions.data(), m.vertex_count() * 12), 0);
  EXPECT_EQ(position.minValues[1], static_cast<double>(bounds(m).min.y()));

  const tinygltf::Accessor& indices = model.accessors[primitive.indices];
  EXPECT_EQ(indices.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  EXPECT_EQ(indices.count, 3 * m.face_count());
  const tinygltf::Accessor& color = model.accessors[primitive.attributes.at("COLOR_0")];
  EXPECT_TRUE(color.normalized);
  EXPECT_EQ(color.type, TINYGLTF_TYPE_VEC4);
}

// What other tools write: interleaved attributes, float and ushort colours, 8- and 16-bit indices,
// non-indexed primitives, strips, several meshes. Built and written by tinygltf.
TEST(Glb, ReadsWhatTinyGltfWrites) {
  tinygltf::Model model;
  model.buffers.emplace_back();
  std::vector<unsigned char>& data = model.buffers[0].data;
  const auto add_view = [&](const void* bytes, std::size_t length, int stride) {
    while (data.size() % 4 != 0) data.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = length;
    view.byteStride = static_cast<std::size_t>(stride);
    const auto* p = static_cast<const unsigned char*>(bytes);
    data.insert(data.end(), p, p + length);
    model.bufferViews.push_back(view);
    return static_cast<int>(model.bufferViews.size() - 1);
  };
  const auto add_accessor = [&](int view, std::size_t offset, int component_type, int type, std::size_t count,
                                bool normalized = false) {
    tinygltf::Accessor accessor;
    accessor.bufferView = view;
    accessor.byteOffset = offset;
    accessor.componentType = component_type;
    accessor.type = type;
    accessor.count = count;
    accessor.normalized = normalized;
    model.accessors.push_back(accessor);
    return static_cast<int>(model.accessors.size() - 1);
  };

  // Mesh 0, primitive 0: a quad with interleaved position + normal (stride 24), float RGB, ushort indices.
  const float interleaved[] = {0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1};
  const float rgb[] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0.5f, 0.5f, 0.5f};
  const std::uint16_t quad_indices[] = {0, 1, 2, 0, 2, 3};
  const int interleaved_view = add_view(interleaved, sizeof interleaved, 24);
  tinygltf::Primitive quad;
  quad.mode = TINYGLTF_MODE_TRIANGLES;
  quad.attributes["POSITION"] = add_accessor(interleaved_view, 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
  quad.attributes["NORMAL"] = add_accessor(interleaved_view, 12, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
  quad.attributes["COLOR_0"] =
      add_accessor(add_view(rgb, sizeof rgb, 0), 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
  quad.indices = add_accessor(add_view(quad_indices, sizeof quad_indices, 0), 0,
                              TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, 6);

  // Primitive 1: one triangle without indices, with normalized ushort RGBA colours.
  const float triangle[] = {2, 0, 0, 3, 0, 0, 2, 1, 0};
  const std::uint16_t rgba16[] = {65535, 0, 0, 65535, 0, 32896, 0, 0, 257, 514, 771, 1028};
  tinygltf::Primitive loose;
  loose.mode = TINYGLTF_MODE_TRIANGLES;
  loose.attributes["POSITION"] =
      add_accessor(add_view(triangle, sizeof triangle, 0), 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3);
  loose.attributes["COLOR_0"] = add_accessor(add_view(rgba16, sizeof rgba16, 0), 0,
                                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, 3, true);
  model.meshes.emplace_back();
  model.meshes[0].primitives = {quad, loose};

  // Mesh 1: a strip of two triangles with ubyte indices, normalized ubyte RGB, and no normals.
  const float strip[] = {0, 0, 5, 1, 0, 5, 0, 1, 5, 1, 1, 5};
  const std::uint8_t strip_indices[] = {0, 1, 2, 3};
  const std::uint8_t rgb8[] = {10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120};
  tinygltf::Primitive strip_primitive;
  strip_primitive.mode = TINYGLTF_MODE_TRIANGLE_STRIP;
  strip_primitive.attributes["POSITION"] =
      add_accessor(add_view(strip, sizeof strip, 0), 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
  strip_primitive.attributes["COLOR_0"] = add_accessor(
      add_view(rgb8, sizeof rgb8, 0), 0, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC3, 4, true);
  strip_primitive.indices = add_accessor(add_view(strip_indices, sizeof strip_indices, 0), 0,
                                         TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_SCALAR, 4);
  model.meshes.emplace_back();
  model.meshes[1].primitives = {strip_primitive};
  model.asset.version = "2.0";

  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  ASSERT_TRUE(writer.WriteGltfSceneToStream(&model, stream, false, true));
  const std::string text = stream.str();
  const Mesh m = parse(std::vector<char>(text.begin(), text.end()), "tinygltf.glb");

  ASSERT_EQ(m.vertex_count(), 11u);
  EXPECT_EQ(m.positions[2], Vec3f(1, 1, 0));
  EXPECT_EQ(m.positions[5], Vec3f(3, 0, 0));
  EXPECT_EQ(m.positions[10], Vec3f(1, 1, 5));
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {7, 8, 9}, {9, 8, 10}};
  EXPECT_EQ(m.triangles, expected);
  EXPECT_FALSE(m.has_normals());  // the strip has none, so no vertex set is complete
  ASSERT_TRUE(m.has_colors());
  EXPECT_EQ(m.colors[0], (Rgba8{255, 0, 0, 255}));
  EXPECT_EQ(m.colors[3], (Rgba8{128, 128, 128, 255}));
  EXPECT_EQ(m.colors[4], (Rgba8{255, 0, 0, 255}));
  EXPECT_EQ(m.colors[5], (Rgba8{0, 128, 0, 0}));
  EXPECT_EQ(m.colors[6], (Rgba8{1, 2, 3, 4}));
  EXPECT_EQ(m.colors[8], (Rgba8{40, 50, 60, 255}));
  EXPECT_EQ(m.units, LengthUnit::m);  // glTF's own unit when the file does not say otherwise
}

TEST(Glb, PrimitivesWithoutColoursGetWhiteAndNormalsSurviveWhenComplete) {
  Glb glb = split(write(painted_sphere()));
  json& primitive = glb.doc["meshes"][0]["primitives"][0];
  json second = primitive;
  second["attributes"].erase("COLOR_0");
  second["attributes"].erase("_SCANPAINT_MATERIAL");
  primitive["attributes"].erase("COLOR_0");
  glb.doc["meshes"][0]["primitives"].push_back(second);
  const Mesh source = painted_sphere();
  const Mesh m = parse(assemble(glb));
  ASSERT_EQ(m.vertex_count(), 2 * source.vertex_count());
  EXPECT_FALSE(m.has_colors());
  ASSERT_TRUE(m.has_normals());
  ASSERT_TRUE(m.has_materials());
  EXPECT_EQ(m.materials[3], source.materials[3]);
  EXPECT_EQ(m.materials[source.vertex_count() + 3], kDefaultMaterial);
  EXPECT_EQ(m.triangles[source.face_count()][0], source.triangles[0][0] + source.vertex_count());
}

TEST(Glb, StanfordBunnyRoundTripWhenPresent) {
  const auto path = test::stanford_bunny_path();
  if (!path) GTEST_SKIP() << "../shared/data/stanford-bunny.obj is not present";
  std::ifstream file(*path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const Mesh m = read_obj(std::span(text.data(), text.size()), *path);
  ASSERT_EQ(m.vertex_count(), 35947u);
  const Mesh back = parse(write(m));
  expect_bitwise_equal(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
}

// Blender's exporter gives every corner its own vertex (per-corner colours); a soup of the sphere's
// triangles, each corner coloured by its triangle.
Mesh corner_split(const Mesh& indexed) {
  Mesh soup;
  for (std::size_t f = 0; f < indexed.face_count(); ++f) {
    Triangle t;
    for (int c = 0; c < 3; ++c) {
      t[c] = static_cast<std::uint32_t>(soup.positions.size());
      soup.positions.push_back(indexed.positions[indexed.triangles[f][c]]);
      soup.colors.push_back({static_cast<std::uint8_t>(f), static_cast<std::uint8_t>(c), 7, 255});
    }
    soup.triangles.push_back(t);
  }
  return soup;
}

TEST(GlbWeld, WeldOptionMergesSplitCornersInOrderOfFirstOccurrence) {
  const Mesh sphere = test::icosphere(2);
  const Mesh soup = corner_split(sphere);
  const std::vector<char> bytes = write(soup);
  const std::span<const char> span(bytes.data(), bytes.size());

  const Mesh kept = read_mesh_from_memory(span, MeshFormat::glb, "split.glb");
  EXPECT_EQ(kept.vertex_count(), 3 * sphere.face_count());  // without the option, nothing changes

  ReadOptions weld;
  weld.weld = true;
  const Mesh welded = read_mesh_from_memory(span, MeshFormat::glb, "split.glb", weld);
  ASSERT_EQ(welded.vertex_count(), sphere.vertex_count());
  // Independently: the n-th distinct position met in corner order becomes vertex n.
  std::map<std::array<float, 3>, std::uint32_t> seen;
  std::vector<std::uint32_t> expected_index(soup.vertex_count());
  for (std::size_t i = 0; i < soup.vertex_count(); ++i) {
    const Vec3f& p = soup.positions[i];
    const auto [it, inserted] = seen.try_emplace({p.x(), p.y(), p.z()}, static_cast<std::uint32_t>(seen.size()));
    expected_index[i] = it->second;
    if (inserted) {
      EXPECT_EQ(welded.positions[it->second], p);
      EXPECT_EQ(welded.colors[it->second], soup.colors[i]) << "the first occurrence's colour is kept";
    }
  }
  for (std::size_t f = 0; f < soup.face_count(); ++f) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(welded.triangles[f][c], expected_index[soup.triangles[f][c]]);
  }
  // Deterministic, and a second weld finds nothing more.
  Mesh again = read_mesh_from_memory(span, MeshFormat::glb, "split.glb", weld);
  EXPECT_EQ(again.triangles, welded.triangles);
  EXPECT_EQ(weld_by_position(again), 0u);
  EXPECT_EQ(again.positions, welded.positions);
}

TEST(GlbWeld, SignedZerosWeldAndUnreferencedDuplicatesGo) {
  Mesh m;
  m.positions = {{0.0f, 1, 0}, {1, 0, 0}, {-0.0f, 1, 0}, {0, 0, 1}, {1, 0, 0}};
  m.triangles = {{0, 1, 3}, {2, 3, 1}};
  compute_vertex_normals(m);
  EXPECT_EQ(weld_by_position(m), 2u);
  ASSERT_EQ(m.vertex_count(), 3u);
  EXPECT_EQ(m.normals.size(), 3u);
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 2, 1}}));
}

// Failure classes: each names the file and the byte offset.

TEST(GlbErrors, RequiredExtensionsAreRefusedByName) {
  for (const char* extension : {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_mesh_quantization"}) {
    Glb glb = split(write(test::tetrahedron()));
    glb.doc["extensionsUsed"] = json::array({extension});
    glb.doc["extensionsRequired"] = json::array({extension});
    EXPECT_IO_ERROR(parse(assemble(glb), "ext.glb"), "ext.glb: byte 20", extension, "does not support");
    // Merely used (with uncompressed fallback data): read as usual.
    glb.doc.erase("extensionsRequired");
    EXPECT_EQ(parse(assemble(glb)).vertex_count(), 4u);
  }
  // Extensions about materials and textures do not change the geometry.
  Glb glb = split(write(test::tetrahedron()));
  glb.doc["extensionsRequired"] = json::array({"KHR_materials_unlit", "KHR_texture_transform"});
  EXPECT_EQ(parse(assemble(glb)).vertex_count(), 4u);
}

// What a Draco file looks like to a reader that ignores the extension: accessors with no bufferView.
TEST(GlbErrors, AccessorsWithoutDataAreRefusedNotReadAsZeros) {
  Glb glb = split(write(test::tetrahedron()));
  json& primitive = glb.doc["meshes"][0]["primitives"][0];
  glb.doc["accessors"][primitive["attributes"]["POSITION"].get<int>()].erase("bufferView");
  EXPECT_IO_ERROR(parse(assemble(glb), "draco.glb"), "draco.glb: byte 20", "accessor 0", "no bufferView");
  glb = split(write(test::tetrahedron()));
  glb.doc["accessors"][glb.doc["meshes"][0]["primitives"][0]["indices"].get<int>()].erase("bufferView");
  EXPECT_IO_ERROR(parse(assemble(glb), "indices.glb"), "indices.glb: byte 20", "no bufferView");
}

TEST(GlbErrors, NotAGlbFile) {
  std::vector<char> bytes = write(test::tetrahedron());
  bytes[0] = 'x';
  EXPECT_IO_ERROR(parse(bytes, "magic.glb"), "magic.glb: byte 0", "not a GLB file");
  EXPECT_IO_ERROR(parse(std::vector<char>(5, 'g'), "short.glb"), "short.glb: byte 5", "truncated GLB");
}

TEST(GlbErrors, TruncatedFile) {
  std::vector<char> bytes = write(test::tetrahedron());
  ASSERT_GT(bytes.size(), 4u);
  bytes.erase(bytes.end() - 4, bytes.end());  // not resize(): GCC 12 -O1 with ASan misreads its fill bound
  EXPECT_IO_ERROR(parse(bytes, "cut.glb"), "cut.glb: byte 8", "truncated GLB");
}

TEST(GlbErrors, ChunkBeyondTheFile) {
  std::vector<char> bytes = write(test::tetrahedron());
  const std::uint32_t huge = 1u << 30;
  std::memcpy(bytes.data() + 12, &huge, 4);
  EXPECT_IO_ERROR(parse(bytes, "chunk.glb"), "chunk.glb: byte 12", "a chunk declares 1073741824 bytes");
}

TEST(GlbErrors, InvalidJson) {
  std::vector<char> bytes = write(test::tetrahedron());
  bytes[20] = '[';
  bytes[21] = '}';
  EXPECT_IO_ERROR(parse(bytes, "json.glb"), "json.glb: byte 21", "invalid JSON");
}

TEST(GlbErrors, AccessorOutsideItsBufferView) {
  Glb glb = split(write(test::tetrahedron()));
  json& position = glb.doc["accessors"][glb.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()];
  position["count"] = 5;  // the view holds 4 positions
  std::vector<char> bytes = assemble(glb);
  EXPECT_IO_ERROR(parse(bytes, "count.glb"), "count.glb: byte " + std::to_string(bin_data_offset(bytes)),
                  "accessor 0: 5 elements of 12 bytes");
  position["count"] = 4;
  position["byteOffset"] = 4;
  bytes = assemble(glb);
  EXPECT_IO_ERROR(parse(bytes, "offset.glb"), "offset.glb: byte " + std::to_string(bin_data_offset(bytes) + 4),
                  "run past the end of its bufferView");
  position["byteOffset"] = 0;
  glb.doc["accessors"][1]["count"] = 18446744073709551615ull;
  EXPECT_IO_ERROR(parse(assemble(glb), "huge.glb"), "huge.glb: byte", "run past the end");
}

TEST(GlbErrors, BufferViewOutsideTheBuffer) {
  Glb glb = split(write(test::tetrahedron()));
  glb.doc["bufferViews"][1]["byteOffset"] = 1000;
  std::vector<char> bytes = assemble(glb);
  EXPECT_IO_ERROR(parse(bytes, "view.glb"), "view.glb: byte " + std::to_string(bin_data_offset(bytes) + 96),
                  "bufferView 1: bytes [1000, 1048) lie outside buffer 0 (96 bytes)");
  glb.doc["bufferViews"][1]["byteOffset"] = 48;
  glb.doc["buffers"][0]["byteLength"] = 4096;
  bytes = assemble(glb);
  EXPECT_IO_ERROR(parse(bytes, "buffer.glb"), "buffer.glb: byte " + std::to_string(bin_data_offset(bytes)),
                  "buffer 0 declares 4096 bytes");
}

TEST(GlbErrors, IndexOutOfRange) {
  Glb glb = split(write(test::tetrahedron()));
  // Indices follow the 4 positions (48 bytes); make the fifth index 4.
  const std::uint32_t bad = 4;
  std::memcpy(glb.bin.data() + 48 + 4 * 4, &bad, 4);
  const std::vector<char> bytes = assemble(glb);
  EXPECT_IO_ERROR(parse(bytes, "index.glb"), "index.glb: byte " + std::to_string(bin_data_offset(bytes) + 64),
                  "index 4 out of range (4 vertices)");
}

TEST(GlbErrors, NonFinitePosition) {
  Glb glb = split(write(test::tetrahedron()));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(glb.bin.data() + 2 * 12 + 8, &nan, 4);  // vertex 2, z
  const std::vector<char> bytes = assemble(glb);
  EXPECT_IO_ERROR(parse(bytes, "nan.glb"), "nan.glb: byte " + std::to_string(bin_data_offset(bytes) + 24),
                  "non-finite POSITION at vertex 2");
}

TEST(GlbErrors, UnsupportedContent) {
  Glb glb = split(write(test::tetrahedron()));
  glb.doc["buffers"][0]["uri"] = "external.bin";
  EXPECT_IO_ERROR(parse(assemble(glb), "uri.glb"), "uri.glb: byte 20", "external data");
  glb = split(write(test::tetrahedron()));
  glb.doc["accessors"][0]["componentType"] = 5121;
  EXPECT_IO_ERROR(parse(assemble(glb), "type.glb"), "type.glb: byte 20", "POSITION", "not supported");
  glb = split(write(test::tetrahedron()));
  glb.doc["meshes"][0]["primitives"][0]["attributes"].erase("POSITION");
  EXPECT_IO_ERROR(parse(assemble(glb), "noposition.glb"), "noposition.glb: byte 20", "no POSITION");
  glb = split(write(test::tetrahedron()));
  glb.doc["meshes"][0]["primitives"][0]["indices"] = 7;
  EXPECT_IO_ERROR(parse(assemble(glb), "missing.glb"), "missing.glb: byte 20", "accessors[7], which does not exist");
}

}  // namespace
}  // namespace scanpaint::io
