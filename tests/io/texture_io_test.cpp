// Textured meshes in and out: OBJ + MTL + images, GLB with TEXCOORD_0 and an embedded baseColorTexture, PLY
// with texcoord lists and TextureFile comments. Files are written by hand (or by tinygltf and
// stb_image_write) so the readers are checked against what other tools write, and the round trips compare
// texture coordinates by corner bit for bit and images texel for texel.

#include <gtest/gtest.h>
#include <stb_image_write.h>
#include <tiny_gltf.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "expect_io_error.h"
#include "io/formats.h"
#include "io/image_file.h"
#include "io/mesh_io.h"
#include "support/temp_dir.h"
#include "support/textured_meshes.h"

namespace scanpaint::io {
namespace {

using test::corner_uv;
using test::patterned_texture;
using test::TempDir;
using test::textured_cube;

void write_text(const std::filesystem::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

void write_png_file(const std::filesystem::path& path, const Texture& t) {
  ASSERT_TRUE(stbi_write_png(path.c_str(), t.width, t.height, 4, t.texels.data(), t.width * 4));
}

bool same_bits(const Vec2f& a, const Vec2f& b) {
  return std::bit_cast<std::uint32_t>(a.x()) == std::bit_cast<std::uint32_t>(b.x()) &&
         std::bit_cast<std::uint32_t>(a.y()) == std::bit_cast<std::uint32_t>(b.y());
}

// Per-corner texture coordinates and per-face textures equal bit for bit, images texel for texel, same
// vertices and faces.
void expect_same_textured_mesh(const Mesh& expected, const Mesh& actual) {
  ASSERT_EQ(actual.vertex_count(), expected.vertex_count());
  ASSERT_EQ(actual.triangles, expected.triangles);
  for (std::size_t v = 0; v < expected.vertex_count(); ++v) ASSERT_EQ(actual.positions[v], expected.positions[v]) << v;
  ASSERT_TRUE(actual.has_uvs());
  for (std::size_t f = 0; f < expected.face_count(); ++f)
    for (std::size_t k = 0; k < 3; ++k)
      ASSERT_TRUE(same_bits(corner_uv(actual, f, k), corner_uv(expected, f, k)))
          << "face " << f << " corner " << k << ": " << corner_uv(actual, f, k).transpose() << " instead of "
          << corner_uv(expected, f, k).transpose();
  ASSERT_EQ(actual.textures.size(), expected.textures.size());
  for (std::size_t t = 0; t < expected.textures.size(); ++t) {
    EXPECT_EQ(actual.textures[t].width, expected.textures[t].width);
    EXPECT_EQ(actual.textures[t].height, expected.textures[t].height);
    EXPECT_TRUE(actual.textures[t].texels == expected.textures[t].texels) << "texture " << t;
  }
  for (std::size_t f = 0; f < expected.face_count(); ++f)
    EXPECT_EQ(actual.face_texture(f), expected.face_texture(f)) << "face " << f;
}

struct Warnings {
  std::vector<std::string> messages;
  ReadOptions options() {
    ReadOptions o;
    o.warning = [this](const std::string& m) { messages.push_back(m); };
    return o;
  }
};

// A quad of two triangles whose shared diagonal is a seam on one end (vertex 2 has two vt), two materials.
constexpr std::string_view kQuadObj =
    "mtllib quad.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0.25 0.75\nvt 0 1\n"
    "usemtl red\n"
    "f 1/1 2/2 3/3\n"
    "usemtl picture\n"
    "f 1/1/1 3/4/1 4/5/1\n";

TEST(TexturedObj, ReadsMtlTexturesUvsAndSeams) {
  TempDir dir;
  const Texture picture = patterned_texture(4, 3, 7);
  const Texture other = patterned_texture(2, 5, 50);
  write_png_file(dir / "pic one.png", picture);
  write_png_file(dir / "other.png", other);
  write_text(dir / "quad.mtl",
             "newmtl red\nKd 1 0 0\nmap_Kd -s 1 1 1 -clamp on -bm 0.5 other.png\n"
             "newmtl picture\nKd 0.5 0.5 0.5\nmap_Kd pic one.png\n");
  write_text(dir / "quad.obj", "# vn lines are not needed for 1/1/1 corners to parse\nvn 0 0 1\n" + std::string(kQuadObj));
  Warnings warnings;
  const Mesh m = read_mesh(dir / "quad.obj", warnings.options());
  EXPECT_TRUE(warnings.messages.empty()) << warnings.messages.front();
  ASSERT_EQ(m.vertex_count(), 4u);
  ASSERT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}}));
  ASSERT_EQ(m.uv_triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 3, 4}}));
  EXPECT_EQ(m.uvs[3], Vec2f(0.25f, 0.75f));
  // Vertex 2 is on a seam: (1, 1) in face 0, (0.25, 0.75) in face 1.
  EXPECT_NE(corner_uv(m, 0, 2), corner_uv(m, 1, 1));
  ASSERT_EQ(m.textures.size(), 2u);
  EXPECT_EQ(m.textures[0].name, "other.png");  // first used: material red
  EXPECT_TRUE(m.textures[0].texels == other.texels);
  EXPECT_EQ(m.textures[1].name, "pic one.png");
  EXPECT_TRUE(m.textures[1].texels == picture.texels);
  EXPECT_EQ(m.face_textures, (std::vector<std::uint16_t>{0, 1}));
  EXPECT_NO_THROW(m.validate());
}

TEST(TexturedObj, MissingImageIsAWarningAndTheUvsStay) {
  TempDir dir;
  write_text(dir / "quad.mtl", "newmtl red\nmap_Kd gone.png\nnewmtl picture\nmap_Kd gone.png\n");
  write_text(dir / "quad.obj", kQuadObj);
  Warnings warnings;
  const Mesh m = read_mesh(dir / "quad.obj", warnings.options());
  ASSERT_EQ(warnings.messages.size(), 1u);  // one image, named once
  EXPECT_NE(warnings.messages[0].find("gone.png"), std::string::npos) << warnings.messages[0];
  EXPECT_NE(warnings.messages[0].find("quad.obj"), std::string::npos) << warnings.messages[0];
  EXPECT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.uv_triangles.size(), 2u);
  EXPECT_TRUE(m.textures.empty());
  EXPECT_NO_THROW(m.validate());
}

TEST(TexturedObj, OneMissingImageOfTwoBecomesItsKdColour) {
  TempDir dir;
  write_png_file(dir / "there.png", patterned_texture(3, 3, 1));
  write_text(dir / "quad.mtl", "newmtl red\nKd 1 0 0\nmap_Kd gone.png\nnewmtl picture\nmap_Kd there.png\n");
  write_text(dir / "quad.obj", kQuadObj);
  Warnings warnings;
  const Mesh m = read_mesh(dir / "quad.obj", warnings.options());
  ASSERT_EQ(warnings.messages.size(), 1u);
  ASSERT_EQ(m.textures.size(), 2u);
  EXPECT_EQ(m.textures[0].width, 1);
  EXPECT_EQ(m.textures[0].texels[0], (Rgba8{255, 0, 0, 255}));
  EXPECT_EQ(m.textures[1].width, 3);
  EXPECT_EQ(m.face_textures, (std::vector<std::uint16_t>{0, 1}));
}

TEST(TexturedObj, MissingMtlAndUndefinedMaterialAreWarnings) {
  TempDir dir;
  write_text(dir / "quad.obj", kQuadObj);
  Warnings warnings;
  const Mesh m = read_mesh(dir / "quad.obj", warnings.options());
  ASSERT_GE(warnings.messages.size(), 1u);
  EXPECT_NE(warnings.messages[0].find("quad.mtl"), std::string::npos) << warnings.messages[0];
  EXPECT_EQ(m.uv_triangles.size(), 2u);
  EXPECT_TRUE(m.textures.empty());
}

TEST(TexturedObj, FromMemoryReadsNoOtherFile) {
  Warnings warnings;
  const Mesh m = read_obj(std::span(kQuadObj.data(), kQuadObj.size()), "quad.obj", warnings.options());
  ASSERT_EQ(warnings.messages.size(), 1u + 2u);  // the mtllib, then the two materials it would define
  EXPECT_NE(warnings.messages[0].find("not read"), std::string::npos) << warnings.messages[0];
  EXPECT_EQ(m.uv_triangles.size(), 2u);
}

TEST(TexturedObj, FacesWithoutVtGetZeroAndBadIndicesNameTheLine) {
  constexpr std::string_view mixed = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nf 1 2 3\nf 1/1 2/1 3/1\n";
  const Mesh m = read_obj(std::span(mixed.data(), mixed.size()), "mixed.obj");
  ASSERT_EQ(m.uv_triangles.size(), 2u);
  EXPECT_EQ(corner_uv(m, 0, 0), Vec2f(0, 0));
  EXPECT_EQ(corner_uv(m, 1, 2), Vec2f(0.5f, 0.5f));
  constexpr std::string_view bad = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/2\n";
  EXPECT_IO_ERROR(read_obj(std::span(bad.data(), bad.size()), "bad.obj"), "bad.obj", "line 5",
                  "texture coordinate index 2");
  constexpr std::string_view relative = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-2 2/1 3/1\n";
  EXPECT_IO_ERROR(read_obj(std::span(relative.data(), relative.size()), "rel.obj"), "rel.obj", "line 5");
  // vt indices in a file without vt lines are ignored, with a warning (as before texture coordinates were read).
  constexpr std::string_view no_vt = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/-1 2/2 3/3\n";
  Warnings warnings;
  const Mesh plain = read_obj(std::span(no_vt.data(), no_vt.size()), "novt.obj", warnings.options());
  EXPECT_FALSE(plain.has_uvs());
  ASSERT_EQ(warnings.messages.size(), 1u);
  EXPECT_NE(warnings.messages[0].find("no vt lines"), std::string::npos);
  constexpr std::string_view nan = "v 0 0 0\nvt nan 0\n";
  EXPECT_IO_ERROR(read_obj(std::span(nan.data(), nan.size()), "nan.obj"), "nan.obj", "line 2");
}

TEST(TexturedPly, PerVertexUvsAndTextureFile) {
  TempDir dir;
  const Texture t = patterned_texture(4, 4, 3);
  write_png_file(dir / "skin.png", t);
  for (const char* names : {"texture_u texture_v", "s t", "u v"}) {
    const std::string u(names, std::strchr(names, ' ')), v(std::strchr(names, ' ') + 1);
    write_text(dir / "tri.ply", "ply\nformat ascii 1.0\ncomment TextureFile skin.png\nelement vertex 3\n"
                                "property float x\nproperty float y\nproperty float z\nproperty float " + u +
                                    "\nproperty float " + v +
                                    "\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                    "0 0 0 0.1 0.2\n1 0 0 0.9 0.2\n0 1 0 0.1 0.8\n3 0 1 2\n");
    Warnings warnings;
    const Mesh m = read_mesh(dir / "tri.ply", warnings.options());
    EXPECT_TRUE(warnings.messages.empty());
    ASSERT_EQ(m.uv_triangles, m.triangles) << names;
    EXPECT_EQ(m.uvs[1], Vec2f(0.9f, 0.2f)) << names;
    ASSERT_EQ(m.textures.size(), 1u);
    EXPECT_TRUE(m.textures[0].texels == t.texels);
  }
}

TEST(TexturedPly, FaceTexcoordListsKeepSeamsAndTexnumber) {
  TempDir dir;
  write_png_file(dir / "a.png", patterned_texture(2, 2, 1));
  write_png_file(dir / "b b.png", patterned_texture(3, 2, 2));
  // A quad: vertex 0 and 2 shared; vertex 2 gets different UVs in the two faces (a seam), vertex 0 the same.
  write_text(dir / "quad.ply",
             "ply\nformat ascii 1.0\ncomment TextureFile a.png\ncomment TextureFile b b.png\nelement vertex 4\n"
             "property float x\nproperty float y\nproperty float z\nelement face 2\n"
             "property list uchar int vertex_indices\nproperty list uchar float texcoord\nproperty int texnumber\n"
             "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
             "3 0 1 2 6 0 0 1 0 1 1 0\n3 0 2 3 6 0 0 0.5 0.5 0 1 1\n");
  const Mesh m = read_mesh(dir / "quad.ply");
  ASSERT_EQ(m.vertex_count(), 4u);
  ASSERT_EQ(m.uvs.size(), 5u);  // vertex 0 once, vertex 2 twice
  EXPECT_EQ(m.uv_triangles[0][0], m.uv_triangles[1][0]);
  EXPECT_NE(m.uv_triangles[0][2], m.uv_triangles[1][1]);
  EXPECT_EQ(corner_uv(m, 1, 1), Vec2f(0.5f, 0.5f));
  ASSERT_EQ(m.textures.size(), 2u);
  EXPECT_EQ(m.textures[1].name, "b b.png");
  EXPECT_EQ(m.face_textures, (std::vector<std::uint16_t>{0, 1}));

  write_text(dir / "bad.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 1\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\n"
             "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 4 0 0 1 0\n");
  EXPECT_IO_ERROR(read_mesh(dir / "bad.ply"), "bad.ply", "line 14", "texcoord list of 4 values");
}

void round_trip(const char* file_name, const WriteOptions& options = {}) {
  TempDir dir;
  const Mesh cube = textured_cube();
  write_mesh(cube, dir / file_name, options);
  Warnings warnings;
  const Mesh back = read_mesh(dir / file_name, warnings.options());
  EXPECT_TRUE(warnings.messages.empty()) << warnings.messages.front();
  expect_same_textured_mesh(cube, back);
  // One texture too (no face_textures, no texnumber).
  const Mesh single = textured_cube(false);
  write_mesh(single, dir / file_name, options);
  expect_same_textured_mesh(single, read_mesh(dir / file_name));
}

TEST(TexturedRoundTrip, Glb) { round_trip("cube.glb"); }
TEST(TexturedRoundTrip, ObjMtlPng) {
  round_trip("cube.obj");
  TempDir dir;
  write_mesh(textured_cube(), dir / "cube.obj");
  EXPECT_TRUE(std::filesystem::exists(dir / "cube.mtl"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cube_texture0.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cube_texture1.png"));
  // The PNG beside it is the texture, texel for texel, as an ordinary image reader sees it.
  const ImageRgba8 png = read_image_file(dir / "cube_texture1.png");
  EXPECT_TRUE(png.pixels == textured_cube().textures[1].texels);
}
TEST(TexturedRoundTrip, PlyBinary) { round_trip("cube.ply"); }
TEST(TexturedRoundTrip, PlyAscii) {
  WriteOptions ascii;
  ascii.ascii = true;
  round_trip("cube.ply", ascii);
}

// A mesh that fails to write leaves neither the mesh nor its images behind.
TEST(TexturedRoundTrip, NothingHalfWritten) {
  TempDir dir;
  Mesh broken = textured_cube();
  broken.uv_triangles[3][1] = 999;
  EXPECT_THROW(write_mesh(broken, dir / "cube.obj"), IoError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// tinygltf (a second glTF implementation, decoding the image with its own stb) finds at each face's UV
// centroid the texel that scanpaint's convention (v up, row 0 at the top) puts there.
TEST(TexturedGlb, TinyGltfSeesEachTexelWhereTheUvsSay) {
  const Mesh cube = textured_cube();
  MemorySink sink;
  write_glb(cube, sink);
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error, warning;
  ASSERT_TRUE(loader.LoadBinaryFromMemory(&model, &error, &warning,
                                          reinterpret_cast<const unsigned char*>(sink.bytes().data()),
                                          static_cast<unsigned>(sink.bytes().size())))
      << error;
  ASSERT_EQ(model.images.size(), 2u);
  std::size_t faces_seen = 0;
  for (const tinygltf::Primitive& primitive : model.meshes[0].primitives) {
    const tinygltf::Image& image =
        model.images[model.textures[model.materials[primitive.material].pbrMetallicRoughness.baseColorTexture.index].source];
    const tinygltf::Accessor& uv_accessor = model.accessors[primitive.attributes.at("TEXCOORD_0")];
    const tinygltf::BufferView& uv_view = model.bufferViews[uv_accessor.bufferView];
    const auto* uvs = reinterpret_cast<const float*>(model.buffers[0].data.data() + uv_view.byteOffset);
    const tinygltf::Accessor& index_accessor = model.accessors[primitive.indices];
    const tinygltf::BufferView& index_view = model.bufferViews[index_accessor.bufferView];
    const auto* indices = reinterpret_cast<const std::uint32_t*>(model.buffers[0].data.data() + index_view.byteOffset +
                                                                 index_accessor.byteOffset);
    for (std::size_t c = 0; c < index_accessor.count; c += 3, ++faces_seen) {
      Vec2f gltf_centroid = Vec2f::Zero();
      for (std::size_t k = 0; k < 3; ++k) gltf_centroid += Vec2f(uvs[2 * indices[c + k]], uvs[2 * indices[c + k] + 1]) / 3.0f;
      const int gx = static_cast<int>(gltf_centroid.x() * static_cast<float>(image.width));
      const int gy = static_cast<int>(gltf_centroid.y() * static_cast<float>(image.height));  // glTF: v down
      const unsigned char* g = image.image.data() + (static_cast<std::size_t>(gy) * image.width + gx) * 4;

      const std::size_t f = faces_seen;
      Vec2f centroid = Vec2f::Zero();
      for (std::size_t k = 0; k < 3; ++k) centroid += corner_uv(cube, f, k) / 3.0f;
      const Texture& t = cube.textures[cube.face_texture(f)];
      const int x = static_cast<int>(centroid.x() * static_cast<float>(t.width));
      const int y = static_cast<int>((1.0f - centroid.y()) * static_cast<float>(t.height));  // v up
      const Rgba8 expected = t.texels[static_cast<std::size_t>(y) * static_cast<std::size_t>(t.width) + static_cast<std::size_t>(x)];
      EXPECT_EQ(Rgba8({g[0], g[1], g[2], g[3]}), expected) << "face " << f;
    }
  }
  EXPECT_EQ(faces_seen, cube.face_count());
}

// A GLB as other tools write it (tinygltf here): an embedded PNG, per-vertex TEXCOORD_0 as stored.
TEST(TexturedGlb, ReadsAnEmbeddedTextureOthersWrite) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  const Texture picture = patterned_texture(4, 2, 5);
  std::vector<unsigned char> png;
  stbi_write_png_to_func(
      [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<unsigned char>*>(context);
        out->insert(out->end(), static_cast<unsigned char*>(data), static_cast<unsigned char*>(data) + size);
      },
      &png, picture.width, picture.height, 4, picture.texels.data(), picture.width * 4);
  const float positions[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const float uvs[] = {0.125f, 0.25f, 0.875f, 0.25f, 0.125f, 0.75f};
  const std::uint16_t indices[] = {0, 1, 2, 0};  // padded to 4 bytes
  std::vector<unsigned char>& data = model.buffers.emplace_back().data;
  const auto add_view = [&](const void* bytes, std::size_t length) {
    while (data.size() % 4 != 0) data.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = length;
    data.insert(data.end(), static_cast<const unsigned char*>(bytes), static_cast<const unsigned char*>(bytes) + length);
    model.bufferViews.push_back(view);
    return static_cast<int>(model.bufferViews.size() - 1);
  };
  const auto add_accessor = [&](int view, int component, int type, std::size_t count) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = component;
    a.type = type;
    a.count = count;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  };
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] =
      add_accessor(add_view(positions, sizeof positions), TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3);
  model.accessors.back().minValues = {0, 0, 0};
  model.accessors.back().maxValues = {1, 1, 0};
  primitive.attributes["TEXCOORD_0"] =
      add_accessor(add_view(uvs, sizeof uvs), TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, 3);
  primitive.indices =
      add_accessor(add_view(indices, 6), TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, 3);
  tinygltf::Image image;
  image.bufferView = add_view(png.data(), png.size());
  image.mimeType = "image/png";
  image.name = "picture";
  model.images.push_back(image);
  tinygltf::Texture texture;
  texture.source = 0;
  model.textures.push_back(texture);
  tinygltf::Material material;
  material.pbrMetallicRoughness.baseColorTexture.index = 0;
  model.materials.push_back(material);
  primitive.material = 0;
  model.meshes.emplace_back().primitives.push_back(primitive);
  model.nodes.emplace_back().mesh = 0;
  model.scenes.emplace_back().nodes.push_back(0);
  model.defaultScene = 0;
  tinygltf::TinyGLTF writer;
  std::ostringstream stream;
  ASSERT_TRUE(writer.WriteGltfSceneToStream(&model, stream, false, true));
  const std::string bytes = stream.str();

  const Mesh m = read_glb(std::span(bytes.data(), bytes.size()), "other.glb");
  ASSERT_EQ(m.vertex_count(), 3u);
  ASSERT_EQ(m.uv_triangles, m.triangles);
  EXPECT_EQ(m.uvs[1], Vec2f(0.875f, 0.25f));
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_EQ(m.textures[0].name, "picture");
  // Rows flipped: the glTF image's top row (v = 0) is scanpaint's bottom row (v = 0).
  ASSERT_EQ(m.textures[0].height, 2);
  for (int x = 0; x < 4; ++x) {
    EXPECT_EQ(m.textures[0].texels[static_cast<std::size_t>(x)], picture.texels[static_cast<std::size_t>(4 + x)]);
    EXPECT_EQ(m.textures[0].texels[static_cast<std::size_t>(4 + x)], picture.texels[static_cast<std::size_t>(x)]);
  }
}

}  // namespace
}  // namespace scanpaint::io
