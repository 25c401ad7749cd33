// PLY reader and writer: round trips of meshes built in code, hand-written ascii files, byte-built binary
// files of both byte orders, triangle strips, and one test per failure class.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "core/errors.h"
#include "io/formats.h"
#include "io/mesh_io.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::io {
namespace {

using ::testing::HasSubstr;

Mesh ply_read(const std::string& bytes, const std::filesystem::path& name = "name.ply") {
  return read_ply(std::span<const char>(bytes.data(), bytes.size()), name);
}

std::string ply_write(const Mesh& mesh, const WriteOptions& options = {}) {
  MemorySink sink;
  write_ply(mesh, sink, options);
  return std::string(sink.bytes().begin(), sink.bytes().end());
}

// The message of the IoError that reading bytes throws ("" if it throws none).
std::string read_error(const std::string& bytes) {
  try {
    ply_read(bytes);
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

// Builds binary PLY bodies value by value in either byte order.
class Bytes {
 public:
  explicit Bytes(std::string header, bool big_endian) : data_(std::move(header)), big_endian_(big_endian) {}
  template <class T>
  Bytes& put(T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof value);
    if (big_endian_ != (std::endian::native == std::endian::big)) std::reverse(raw, raw + sizeof raw);
    data_.append(raw, sizeof raw);
    return *this;
  }
  template <class T, class... More>
  Bytes& put(T value, More... more) {
    put(value);
    return put(more...);
  }
  const std::string& str() const { return data_; }
  std::size_t size() const { return data_.size(); }

 private:
  std::string data_;
  bool big_endian_;
};

// A sphere with awkward coordinates, normals, random colours and materials, and an unreferenced vertex.
Mesh rich_mesh(std::uint32_t seed) {
  Mesh m = test::icosphere(3);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-1.0f, 1.0f);
  for (auto& p : m.positions) p = p * 0.1234567f + Vec3f(1.0f / 3.0f, -2.0f / 7.0f, jitter(rng) * 1e-3f);
  m.positions.push_back({1e-38f, -3.0e38f, -0.0f});  // unreferenced; subnormal-adjacent, huge and negative zero
  m.positions.push_back({std::numeric_limits<float>::denorm_min(), 0.1f, 7.0f});
  compute_vertex_normals(m);
  test::randomize_colors(m, seed);
  std::uniform_int_distribution<int> byte(0, 255);
  m.materials.resize(m.positions.size());
  for (auto& mat : m.materials)
    mat = {static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng))};
  m.units = LengthUnit::mm;
  return m;
}

void expect_bit_exact(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(std::memcmp(a[i].data(), b[i].data(), sizeof(Vec3f)), 0)
        << "vertex " << i << ": " << a[i].transpose() << " vs " << b[i].transpose();
}

void expect_same_mesh(const Mesh& a, const Mesh& b) {
  expect_bit_exact(a.positions, b.positions);
  expect_bit_exact(a.normals, b.normals);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.materials, b.materials);
  EXPECT_EQ(a.units, b.units);
}

TEST(Ply, BinaryLittleEndianRoundTripIsExact) {
  const Mesh mesh = rich_mesh(1);
  const std::string bytes = ply_write(mesh);
  EXPECT_THAT(bytes.substr(0, 40), HasSubstr("format binary_little_endian 1.0"));
  expect_same_mesh(ply_read(bytes), mesh);
}

TEST(Ply, BinaryFileHasTheDocumentedLayout) {
  const Mesh mesh = rich_mesh(2);
  const std::string bytes = ply_write(mesh);
  const std::size_t end_header = bytes.find("end_header\n");
  ASSERT_NE(end_header, std::string::npos);
  const std::size_t header_end = end_header + 11;
  const std::string header = bytes.substr(0, header_end);
  EXPECT_THAT(header, HasSubstr("comment units mm\n"));
  EXPECT_THAT(header, HasSubstr("property uchar alpha\nproperty uchar specular\nproperty uchar shininess\n"));
  EXPECT_THAT(header, HasSubstr("property list uchar int vertex_indices\n"));
  // x y z nx ny nz as float, rgba and specular/shininess as uchar; faces are 3 + three ints.
  EXPECT_EQ(bytes.size(), header_end + mesh.vertex_count() * 30 + mesh.face_count() * 13);
  std::uint32_t first_x_bits = 0;
  for (int k = 3; k >= 0; --k)
    first_x_bits = (first_x_bits << 8) | static_cast<unsigned char>(bytes[header_end + static_cast<std::size_t>(k)]);
  EXPECT_EQ(std::bit_cast<float>(first_x_bits), mesh.positions[0].x());
  EXPECT_EQ(bytes[header_end + mesh.vertex_count() * 30], 3);
}

TEST(Ply, FaceLabelsAreAFacePropertyThatReadersSkip) {
  const Mesh mesh = rich_mesh(4);
  std::vector<std::uint32_t> labels(mesh.face_count());
  for (std::size_t f = 0; f < labels.size(); ++f) labels[f] = static_cast<std::uint32_t>(f * 7919 + 3);
  WriteOptions options;
  options.face_labels = labels;
  options.face_label_name = "patch";
  const std::string bytes = ply_write(mesh, options);
  const std::size_t header_end = bytes.find("end_header\n") + 11;
  EXPECT_THAT(bytes.substr(0, header_end), HasSubstr("property list uchar int vertex_indices\nproperty uint patch\n"));
  const std::size_t faces = header_end + mesh.vertex_count() * 30;
  ASSERT_EQ(bytes.size(), faces + mesh.face_count() * 17);
  for (std::size_t f = 0; f < labels.size(); ++f) {
    std::uint32_t value = 0;
    std::memcpy(&value, bytes.data() + faces + 17 * f + 13, 4);
    EXPECT_EQ(value, labels[f]);
  }
  expect_same_mesh(ply_read(bytes), mesh);
  options.ascii = true;
  const std::string text = ply_write(mesh, options);
  const Triangle& t = mesh.triangles[1];
  EXPECT_THAT(text, HasSubstr("\n3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
                                  " " + std::to_string(labels[1]) + "\n"));
  expect_same_mesh(ply_read(text), mesh);
  labels.pop_back();
  options.face_labels = labels;
  EXPECT_THROW(ply_write(mesh, options), InvalidInput);
}

TEST(Ply, AsciiRoundTripIsExact) {
  Mesh mesh = rich_mesh(3);
  // Random bit patterns exercise shortest round-trip printing far beyond "nice" decimals.
  std::mt19937 rng(99);
  for (std::size_t i = 0; i < 200; ++i) {
    Vec3f p;
    for (int k = 0; k < 3; ++k) {
      float f;
      do f = std::bit_cast<float>(static_cast<std::uint32_t>(rng()));
      while (!std::isfinite(f));
      p[k] = f;
    }
    mesh.positions[i] = p;
  }
  WriteOptions options;
  options.ascii = true;
  const std::string text = ply_write(mesh, options);
  EXPECT_THAT(text.substr(0, 20), HasSubstr("format ascii 1.0"));
  expect_same_mesh(ply_read(text), mesh);
}

TEST(Ply, NormalsAreLeftOutOnRequest) {
  const Mesh mesh = rich_mesh(4);
  WriteOptions options;
  options.normals = false;
  const Mesh back = ply_read(ply_write(mesh, options));
  EXPECT_FALSE(back.has_normals());
  expect_bit_exact(back.positions, mesh.positions);
  EXPECT_EQ(back.colors, mesh.colors);
}

TEST(Ply, PlainMeshRoundTripsWithoutOptionalArrays) {
  const Mesh mesh = test::two_components();
  const Mesh back = ply_read(ply_write(mesh));
  expect_same_mesh(back, mesh);
  EXPECT_FALSE(back.has_colors());
  EXPECT_FALSE(back.has_materials());
  EXPECT_EQ(back.units, LengthUnit::unknown);
}

// Large enough that vertices and faces span several parallel batches in both directions.
TEST(Ply, LargeMeshRoundTripsThroughTheParallelPaths) {
  Mesh mesh = test::grid_plane(800, 700, 0.37f, Vec3f(-1.1f, 2.3f, 0.7f));
  test::randomize_colors(mesh, 5);
  ASSERT_GT(mesh.face_count(), std::size_t{1} << 20);
  const Mesh back = ply_read(ply_write(mesh));
  expect_same_mesh(back, mesh);
}

TEST(Ply, WriteMeshAndReadMeshUseTheFileSystem) {
  test::TempDir dir;
  const Mesh mesh = rich_mesh(6);
  write_mesh(mesh, dir / "sphere.ply");
  expect_same_mesh(read_mesh(dir / "sphere.ply"), mesh);
}

TEST(Ply, HandWrittenAsciiWithPolygonsExtrasAndUnknownElements) {
  const std::string text =
      "ply\r\n"
      "format ascii 1.0\r\n"
      "comment units in\r\n"
      "obj_info scanned by hand\r\n"
      "element vertex 7\n"
      "property double x\n"
      "property float confidence\n"
      "property double y\n"
      "property double z\n"
      "property float red\n"
      "property float green\n"
      "property float blue\n"
      "property list uchar int tags\n"
      "property uchar specular\n"
      "element material 2\n"
      "property list uchar float coefficients\n"
      "property int id\n"
      "element face 3\n"
      "property uchar flags\n"
      "property list uchar uint vertex_indices\n"
      "property float quality\n"
      "end_header\n"
      "0 0.5 0 0   1 0 0.5   0 200\n"
      "1 0.5 0 0   0 1 0     2 7 8 10\n"
      "1 0.5 1 0   0 0 1     0 20\n"
      "0 0.5 1 0   1 1 1     1 9 30\n"
      "2 0.5 0 0   0 0 0     0 40\n"
      "3 0.5 1 0   0.25 0.75 2  0 50\n"
      "9 0.5 9 9   0 0 0     0 60\n"  // unreferenced
      "3 0.1 0.2 0.3 17\n"
      "0 1\n"
      "5 4 0 1 2 3 0.9\n"
      "0 5 1 4 5 2 3 0.8\n"
      "1 3 2 1 5 1.0\n";
  const Mesh m = ply_read(text);
  ASSERT_EQ(m.vertex_count(), 7u);
  EXPECT_EQ(m.positions[1], Vec3f(1, 0, 0));
  EXPECT_EQ(m.positions[6], Vec3f(9, 9, 9));
  EXPECT_EQ(m.units, LengthUnit::in);
  ASSERT_TRUE(m.has_colors());
  EXPECT_EQ(m.colors[0], (Rgba8{255, 0, 128, 255}));
  EXPECT_EQ(m.colors[5], (Rgba8{64, 191, 255, 255}));  // 0.25 → 64 (63.75 rounded), 2 clamps to 255
  ASSERT_TRUE(m.has_materials());
  EXPECT_EQ(m.materials[1].specular, 10);
  EXPECT_EQ(m.materials[1].shininess, kDefaultMaterial.shininess);  // not in the file
  EXPECT_FALSE(m.has_normals());
  // The quad fans into 2 triangles, the pentagon into 3.
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}, {1, 2, 3}, {2, 1, 5}};
  EXPECT_EQ(m.triangles, expected);
  EXPECT_EQ(count_unreferenced_vertices(m), 1u);
}

TEST(Ply, AsciiTokensMaySpanLines) {
  // Records are defined by the header, not by line breaks.
  const Mesh m = ply_read("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0\n0 1 0 0 0\n1 0 3\n0 1\n2");
  EXPECT_EQ(m.positions[1], Vec3f(1, 0, 0));
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}}));
}

TEST(Ply, BinaryBigEndianDoublesFloatColoursAndUnknownElements) {
  const std::string header =
      "ply\nformat binary_big_endian 1.0\n"
      "element vertex 5\n"
      "property float64 x\nproperty float64 y\nproperty float64 z\n"
      "property int16 extra\n"
      "property float32 red\nproperty float32 green\nproperty float32 blue\nproperty float32 alpha\n"
      "element edge 2\n"
      "property int vertex1\nproperty int vertex2\nproperty list uint8 int32 more\n"
      "element face 2\n"
      "property list ushort uint vertex_indices\n"
      "end_header\n";
  Bytes b(header, true);
  const double coords[5][3] = {{0.1, 0.2, 0.3}, {1.0 / 3.0, -5.5, 1e-30}, {2, 2, 2}, {-1, 0, 1e20}, {4, 5, 6}};
  const float colours[5][4] = {{1, 0, 0, 1}, {0, 1, 0, 0.5f}, {0, 0, 1, 0}, {0.2f, 0.4f, 0.6f, 0.8f}, {0, 0, 0, 1}};
  for (int v = 0; v < 5; ++v) {
    b.put(coords[v][0], coords[v][1], coords[v][2], std::int16_t{-7});
    b.put(colours[v][0], colours[v][1], colours[v][2], colours[v][3]);
  }
  b.put(0, 1, std::uint8_t{2}, 5, 6).put(1, 2, std::uint8_t{0});
  b.put(std::uint16_t{4}, 0u, 1u, 2u, 3u).put(std::uint16_t{3}, 4u, 2u, 1u);
  const Mesh m = ply_read(b.str());
  ASSERT_EQ(m.vertex_count(), 5u);
  for (int v = 0; v < 5; ++v)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m.positions[v][k], static_cast<float>(coords[v][k])) << v << "," << k;
  EXPECT_EQ(m.colors[1], (Rgba8{0, 255, 0, 128}));
  EXPECT_EQ(m.colors[3], (Rgba8{51, 102, 153, 204}));
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}, {4, 2, 1}}));
}

TEST(Ply, BinaryLittleEndianDoublesWithIntCountsAndUnreferencedVertices) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment units cm\n"
      "element vertex 6\n"
      "property double x\nproperty double y\nproperty double z\n"
      "property double nx\nproperty double ny\nproperty double nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 2\n"
      "property int flags\nproperty list int int vertex_index\n"
      "end_header\n";
  Bytes b(header, false);
  for (int v = 0; v < 6; ++v)
    b.put(v * 0.5, -v * 0.25, 1.0 / (v + 1), 0.0, 0.0, 1.0, std::uint8_t(v), std::uint8_t(10 * v), std::uint8_t(255));
  b.put(0, 5, 0, 1, 2, 3, 4);  // pentagon
  b.put(0, 3, 1, 2, 3);
  const Mesh m = ply_read(b.str());
  ASSERT_EQ(m.vertex_count(), 6u);
  EXPECT_EQ(m.units, LengthUnit::cm);
  EXPECT_EQ(m.positions[4], Vec3f(2.0f, -1.0f, 0.2f));
  ASSERT_TRUE(m.has_normals());
  EXPECT_EQ(m.normals[3], Vec3f(0, 0, 1));
  EXPECT_EQ(m.colors[2], (Rgba8{2, 20, 255, 255}));  // no alpha property: opaque
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {1, 2, 3}}));
  EXPECT_EQ(count_unreferenced_vertices(m), 1u);  // vertex 5
}

TEST(Ply, MixedPolygonsAfterTrianglesFallBackToTheGeneralPath) {
  // The first records look like the all-triangles layout; the quad at the end must still be read right.
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
      "property float z\nelement face 3\nproperty list uchar int vertex_indices\nend_header\n";
  Bytes b(header, false);
  for (int v = 0; v < 5; ++v) b.put(float(v), 0.0f, 0.0f);
  b.put(std::uint8_t{3}, 0, 1, 2).put(std::uint8_t{3}, 2, 3, 4).put(std::uint8_t{4}, 0, 1, 2, 3);
  const Mesh m = ply_read(b.str());
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {2, 3, 4}, {0, 1, 2}, {0, 2, 3}}));
}

TEST(Ply, TrianglesWithOtherFaceScalarsTakeTheFastPath) {
  const std::string header =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty uchar flags\nproperty list uint8 int16 vertex_indices\n"
      "property float quality\nend_header\n";
  Bytes b(header, true);
  for (int v = 0; v < 4; ++v) b.put(float(v), float(v * v), -1.5f);
  b.put(std::uint8_t{9}, std::uint8_t{3}, std::int16_t{0}, std::int16_t{1}, std::int16_t{2}, 0.5f);
  b.put(std::uint8_t{9}, std::uint8_t{3}, std::int16_t{3}, std::int16_t{2}, std::int16_t{1}, 0.5f);
  const Mesh m = ply_read(b.str());
  EXPECT_EQ(m.positions[3], Vec3f(3, 9, -1.5f));
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {3, 2, 1}}));
}

// Strip vertices zig-zag along a band in the z = 0 plane: v[2k] = (k, 0), v[2k+1] = (k, 1).
Mesh read_strip_band(const std::string& strip_indices, int records = 1) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 10\nproperty float x\nproperty float y\nproperty float z\n"
      "element tristrips " +
      std::to_string(records) + "\nproperty list int int vertex_indices\nend_header\n";
  for (int v = 0; v < 10; ++v) text += std::to_string(v / 2) + " " + std::to_string(v % 2) + " 0\n";
  return ply_read(text + strip_indices);
}

TEST(Ply, TristripsAlternateWindingAndRestartAtMinusOne) {
  const Mesh m = read_strip_band("10 0 1 2 3 4 -1 6 7 8 9\n");
  // Strip 0 1 2 3 4: (0,1,2) (2,1,3) (2,3,4). The restart begins 6 7 8 9: (6,7,8) (8,7,9).
  const std::vector<Triangle> expected = {{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {6, 7, 8}, {8, 7, 9}};
  EXPECT_EQ(m.triangles, expected);
  // Independent check of the winding: every non-degenerate triangle of the planar band faces the same way.
  for (const Triangle& t : m.triangles) {
    const Vec3f n = face_normal_weighted(m, t);
    EXPECT_LT(n.z(), 0.0f) << t[0] << " " << t[1] << " " << t[2];
  }
}

TEST(Ply, TristripsDropDegenerateJoinsAndRestartPerRecord) {
  // 0 1 2 3 | 3 4 (degenerate join, swapping parity) ... and a second record starting fresh.
  const Mesh m = read_strip_band("7 0 1 2 3 3 4 5\n3 6 7 8\n", 2);
  // Triangles k: (0,1,2) (2,1,3) (2,3,3)x (3,3,4)x (3,4,5)→ k=4 even: (3,4,5). Record 2: (6,7,8).
  const std::vector<Triangle> expected = {{0, 1, 2}, {2, 1, 3}, {3, 4, 5}, {6, 7, 8}};
  EXPECT_EQ(m.triangles, expected);
}

TEST(Ply, BinaryTristripsAndFacesTogether) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 6\nproperty float x\nproperty float y\n"
      "property float z\nelement tristrips 1\nproperty list int int vertex_indices\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  Bytes b(header, false);
  for (int v = 0; v < 6; ++v) b.put(float(v / 2), float(v % 2), 0.0f);
  b.put(5, 0, 1, 2, -1, 3).put(std::uint8_t{3}, 3, 4, 5);
  const Mesh m = ply_read(b.str());
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{0, 1, 2}, {3, 4, 5}}));
}

TEST(Ply, NonFiniteNormalsAreAllowedButPositionsAreNot) {
  const std::string header = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                             "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n";
  EXPECT_NO_THROW(ply_read(header + "0 0 0 nan 0 0\n"));
  EXPECT_THROW(ply_read(header + "0 nan 0 0 0 1\n"), IoError);
}

// ---- one test per failure class: each names the file and the line or byte ----------------------------

const std::string kAsciiTriangle =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";  // data starts on line 10

std::string binary_header(int vertices, int faces, const std::string& list = "uchar int") {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(faces) +
         "\nproperty list " + list + " vertex_indices\nend_header\n";
}

Bytes binary_triangles(int vertices, const std::vector<Triangle>& faces) {
  Bytes b(binary_header(vertices, static_cast<int>(faces.size())), false);
  for (int v = 0; v < vertices; ++v) b.put(float(v), 0.5f, -0.5f);
  for (const Triangle& t : faces) b.put(std::uint8_t{3}, t[0], t[1], t[2]);
  return b;
}

TEST(PlyErrors, NotAPly) {
  EXPECT_THROW(ply_read("OFF\n3 1 0\n"), IoError);
  EXPECT_THAT(read_error("OFF\n3 1 0\n"), HasSubstr("name.ply: line 1: not a PLY file"));
  EXPECT_THAT(read_error(""), HasSubstr("name.ply: line 1"));
}

TEST(PlyErrors, BadHeaderLine) {
  const std::string text = "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nbogus line\nend_header\n";
  EXPECT_THROW(ply_read(text), IoError);
  EXPECT_THAT(read_error(text), HasSubstr("name.ply: line 5: bad header"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nproperty float x\nend_header\n"), HasSubstr("line 3: bad header"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"),
              HasSubstr("line 3: bad element count"));
  EXPECT_THAT(read_error("ply\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n"),
              HasSubstr("line 6: bad header: no 'format' line"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"),
              HasSubstr("name.ply: line 4: bad header: no 'end_header'"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nproperty float z\nend_header\n"),
              HasSubstr("line 3: vertex element has no scalar property 'x'"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float x\nend_header\n"),
              HasSubstr("line 5: bad header: property 'x' declared twice"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement color 0\nproperty float x\nend_header\n"),
              HasSubstr("line 5: bad header: no 'vertex' element"));
}

TEST(PlyErrors, UnknownFormat) {
  const std::string text = "ply\nformat binary_middle_endian 1.0\nend_header\n";
  EXPECT_THROW(ply_read(text), IoError);
  EXPECT_THAT(read_error(text), HasSubstr("name.ply: line 2: unknown PLY format 'binary_middle_endian'"));
  EXPECT_THAT(read_error("ply\nformat ascii 2.0\nend_header\n"), HasSubstr("line 2: unsupported PLY version"));
}

TEST(PlyErrors, UnsupportedPropertyType) {
  const std::string text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty int64 x\nend_header\n0\n";
  EXPECT_THROW(ply_read(text), IoError);
  EXPECT_THAT(read_error(text), HasSubstr("name.ply: line 4: unsupported property type 'int64'"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\nend_header\n"),
              HasSubstr("line 4: list count type 'float' is not an integer type"));
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n"),
              HasSubstr("line 7: unsupported index type 'float'"));
}

TEST(PlyErrors, TruncatedAscii) {
  // Long numbers, so that the header's counts fit the byte count and the walker meets the end of file.
  const std::string text =
      kAsciiTriangle + "0.000000 0.000000 0.000000\n1.000000 0.000000 0.000000\n0.000000 1.000000\n";
  EXPECT_THROW(ply_read(text), IoError);
  EXPECT_THAT(read_error(text), HasSubstr("name.ply: line 13: element 'vertex' record 2: truncated data"));
  EXPECT_THAT(read_error(kAsciiTriangle + "0.000000 0.000000 0.000000\n1.000000 0.000000 0.000000\n0 1 0\n3 0 1"),
              HasSubstr("line 13: element 'face' record 0: truncated data"));
  // Short data: the header's counts cannot fit, refused before reading.
  EXPECT_THAT(read_error(kAsciiTriangle + "0 0 0\n1 0 0\n0 1\n"),
              HasSubstr("name.ply: line 3: element 'vertex' declares"));
}

TEST(PlyErrors, TruncatedBinary) {
  const Bytes b = binary_triangles(4, {{0, 1, 2}, {1, 2, 3}});
  const std::string cut = b.str().substr(0, b.size() - 2);
  EXPECT_THROW(ply_read(cut), IoError);
  // The last face's count, 13 bytes before the end of the complete file, promises more than is left.
  EXPECT_THAT(read_error(cut), HasSubstr("name.ply: byte " + std::to_string(b.size() - 13) +
                                         ": element 'face' record 1: list count 3 exceeds what the remaining 10 "
                                         "bytes can hold (truncated data"));
  // A fixed-size element cut short.
  Bytes extra("ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
              "property float z\nproperty list uchar float tags\nend_header\n",
              true);
  extra.put(1.f, 2.f, 3.f, std::uint8_t{2}, 4.f);
  EXPECT_THAT(read_error(extra.str()), HasSubstr("byte " + std::to_string(extra.size() - 5) +
                                                 ": element 'vertex' record 0: list count 2 exceeds"));
  Bytes short_value("ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                    "property float z\nproperty list uchar float tags\nend_header\n",
                    true);
  short_value.put(1.f, 2.f, 3.f, std::uint8_t{2}, 4.f, 5.f).put(1.f, 2.f, std::int16_t{0});
  EXPECT_THAT(read_error(short_value.str()), HasSubstr("byte " + std::to_string(short_value.size() - 2) +
                                                       ": element 'vertex' record 1: truncated data: 4 more bytes"));
  // Cut inside the vertices: the header's counts no longer fit, which is refused before reading.
  const std::string header = binary_header(4, 2);
  EXPECT_THAT(read_error(b.str().substr(0, header.size() + 40)), HasSubstr("name.ply: line 3: element 'vertex'"));
}

// A survey-scale grid: 1 cm spacing at UTM-like coordinates, where a float's spacing is 0.03-0.5 m.
struct SurveyGrid {
  std::vector<Vec3d> points;
  std::vector<Triangle> triangles;
};

SurveyGrid survey_grid(int n) {
  SurveyGrid grid;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      grid.points.push_back({500000.123 + 0.01 * i, 4500000.456 + 0.01 * j, 123.4 + 0.001 * ((i * 7 + j * 3) % 5)});
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const auto v = static_cast<std::uint32_t>(j * n + i);
      const auto w = static_cast<std::uint32_t>(n);
      grid.triangles.push_back({v, v + 1, v + w + 1});
      grid.triangles.push_back({v, v + w + 1, v + w});
    }
  return grid;
}

std::string double_ply(const SurveyGrid& grid, bool ascii) {
  std::string header = std::string("ply\nformat ") + (ascii ? "ascii" : "binary_little_endian") +
                       " 1.0\nelement vertex " + std::to_string(grid.points.size()) +
                       "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
                       std::to_string(grid.triangles.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  if (ascii) {
    char buffer[64];
    for (const Vec3d& p : grid.points) {
      for (int k = 0; k < 3; ++k) {
        header.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, p[k]).ptr);
        header += k < 2 ? ' ' : '\n';
      }
    }
    for (const Triangle& t : grid.triangles)
      header += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
    return header;
  }
  Bytes b(header, false);
  for (const Vec3d& p : grid.points) b.put(p.x(), p.y(), p.z());
  for (const Triangle& t : grid.triangles) b.put(std::uint8_t{3}, static_cast<int>(t[0]), static_cast<int>(t[1]), static_cast<int>(t[2]));
  return b.str();
}

TEST(PlyGlobalShift, SurveyCoordinatesKeepTheirPrecision) {
  const SurveyGrid grid = survey_grid(40);
  for (const bool ascii : {false, true}) {
    const Mesh m = ply_read(double_ply(grid, ascii));
    ASSERT_EQ(m.vertex_count(), grid.points.size());
    // A shift of whole units near the centre, so the floats are small.
    EXPECT_EQ(m.global_shift, Vec3d(500000, 4500001, 123)) << "ascii " << ascii;
    std::size_t collapsed = 0;
    for (const Triangle& t : m.triangles) collapsed += face_normal_weighted(m, t).norm() > 0 ? 0 : 1;
    EXPECT_EQ(collapsed, 0u);
    double worst = 0;
    for (std::size_t i = 0; i < grid.points.size(); ++i)
      worst = std::max(worst, (m.positions[i].cast<double>() + m.global_shift - grid.points[i]).cwiseAbs().maxCoeff());
    EXPECT_LT(worst, 1e-6);
    // Without the shift the same file collapses (what float alone did): the check has teeth.
    const Vec3f a = grid.points[0].cast<float>(), b = grid.points[1].cast<float>();
    EXPECT_EQ(a.x(), b.x());
  }
}

TEST(PlyGlobalShift, RoundTripKeepsTheDoubleCoordinatesExactly) {
  const SurveyGrid grid = survey_grid(12);
  for (const bool ascii : {false, true}) {
    const Mesh m = ply_read(double_ply(grid, false));
    WriteOptions options;
    options.ascii = ascii;
    const std::string written = ply_write(m, options);
    EXPECT_NE(written.find("property double x"), std::string::npos);
    const Mesh back = ply_read(written);
    EXPECT_EQ(back.global_shift, m.global_shift);
    ASSERT_EQ(back.source_positions.size(), grid.points.size());
    for (std::size_t i = 0; i < grid.points.size(); ++i) ASSERT_EQ(back.source_positions[i], grid.points[i]) << i;
    expect_bit_exact(back.positions, m.positions);
    EXPECT_EQ(back.triangles, grid.triangles);
  }
  // A vertex moved after reading is written as its float plus the shift.
  Mesh moved = ply_read(double_ply(grid, false));
  moved.positions[5] += Vec3f(0.25f, 0, 0);
  const Mesh back = ply_read(ply_write(moved));
  EXPECT_NEAR(back.source_positions[5].x(), grid.points[5].x() + 0.25, 1e-6);
  EXPECT_EQ(back.source_positions[6], grid.points[6]);
}

TEST(PlyGlobalShift, NoShiftNearTheOriginOrWhenItWouldNotHelp) {
  SurveyGrid grid = survey_grid(3);
  for (Vec3d& p : grid.points) p -= Vec3d(500000, 4500000, 0);
  const Mesh local = ply_read(double_ply(grid, false));
  EXPECT_EQ(local.global_shift, Vec3d::Zero());
  EXPECT_TRUE(local.source_positions.empty());
  // Data spanning the origin to far away: a shift would gain nothing.
  grid.points[0] = {-3e6, 0, 0};
  grid.points[1] = {3e6, 0, 0};
  EXPECT_EQ(ply_read(double_ply(grid, false)).global_shift, Vec3d::Zero());
  // Writing an unshifted mesh stays float.
  EXPECT_NE(ply_write(local).find("property float x"), std::string::npos);
}

// A header that declares fewer records than the body holds is caught at the first byte left over.
TEST(PlyErrors, DataBeyondTheDeclaredCountsAscii) {
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(ply_read(kAsciiTriangle + body + "\n  \r\n").face_count(), 1u);  // trailing whitespace is fine
  const std::string text = kAsciiTriangle + body + "3 2 1 0\n";  // a second face, header says 1
  EXPECT_THAT(read_error(text), HasSubstr("name.ply: line 14: byte " + std::to_string(kAsciiTriangle.size() + body.size()) +
                                          ": 8 bytes of data after the last element"));
  // One vertex more than declared: the faces are read off by one record and data is left over.
  std::string vertices = kAsciiTriangle;
  vertices.replace(vertices.find("vertex 3"), 8, "vertex 2");
  EXPECT_THAT(read_error(vertices + body), HasSubstr("name.ply: line 12: byte"));  // face "0 1 0" has 0 indices
}

TEST(PlyErrors, DataBeyondTheDeclaredCountsBinary) {
  const Bytes two = binary_triangles(4, {{0, 1, 2}, {1, 2, 3}});
  std::string one_declared = two.str();
  one_declared.replace(one_declared.find("face 2"), 6, "face 1");
  EXPECT_THAT(read_error(one_declared),
              HasSubstr("name.ply: byte " + std::to_string(two.size() - 13) + ": 13 bytes of data after the last"));
  EXPECT_EQ(ply_read(two.str() + "\n").face_count(), 2u);
}

// OBJ calls a face with fewer than three vertices an error; so does PLY now, at the face's count.
TEST(PlyErrors, FacesWithFewerThanThreeIndices) {
  const std::string text = kAsciiTriangle;
  std::string two_faces = text;
  two_faces.replace(two_faces.find("face 1"), 6, "face 2");
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_THAT(read_error(two_faces + body + "2 0 1\n"),
              HasSubstr("name.ply: line 14: byte " + std::to_string(two_faces.size() + body.size()) +
                        ": element 'face' record 1: a face with 2 vertex indices"));
  EXPECT_THAT(read_error(two_faces + body + "0\n"), HasSubstr("a face with 0 vertex indices"));

  Bytes b(binary_header(3, 2), false);
  for (int v = 0; v < 3; ++v) b.put(float(v), 0.5f, -0.5f);
  b.put(std::uint8_t{3}, 0, 1, 2);
  const std::size_t count_offset = b.size();
  b.put(std::uint8_t{1}, 2);
  EXPECT_THAT(read_error(b.str()), HasSubstr("name.ply: byte " + std::to_string(count_offset) +
                                             ": element 'face' record 1: a face with 1 vertex indices"));
}

TEST(PlyErrors, IndexOutOfRangeAscii) {
  const std::string text = kAsciiTriangle + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  EXPECT_THROW(ply_read(text), IoError);
  EXPECT_THAT(read_error(text), HasSubstr("name.ply: line 13: element 'face' record 0: vertex index 3 out of range"));
  EXPECT_THAT(read_error(kAsciiTriangle + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
              HasSubstr("vertex index -1 out of range"));
}

TEST(PlyErrors, IndexOutOfRangeBinary) {
  const Bytes b = binary_triangles(4, {{0, 1, 2}, {1, 2, 3}, {3, 4, 0}});
  EXPECT_THROW(ply_read(b.str()), IoError);
  const std::size_t offset = binary_header(4, 3).size() + 4 * 12 + 2 * 13 + 1 + 4;  // face 2, second index
  EXPECT_THAT(read_error(b.str()), HasSubstr("name.ply: byte " + std::to_string(offset) +
                                             ": element 'face' record 2: vertex index 4 out of range (4 vertices)"));
  Bytes negative(binary_header(3, 1), false);
  negative.put(0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f).put(std::uint8_t{3}, 0, -1, 2);
  EXPECT_THAT(read_error(negative.str()), HasSubstr("vertex index -1 out of range"));
  Bytes strip(binary_header(3, 1, "int int").replace(binary_header(3, 1, "int int").find("face"), 4, "tristrips"),
              false);
  strip.put(0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f).put(3, 0, 1, 3);
  EXPECT_THAT(read_error(strip.str()), HasSubstr("element 'tristrips' record 0: vertex index 3 out of range"));
}

TEST(PlyErrors, NonFiniteCoordinateAscii) {
  const std::string text = kAsciiTriangle + "0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n";
  EXPECT_THROW(ply_read(text), IoError);
  EXPECT_THAT(read_error(text), HasSubstr("name.ply: line 11: element 'vertex' record 1: coordinate inf"));
  EXPECT_THAT(read_error(kAsciiTriangle + "0 0 0\n1 0 0\n0 1 nan\n3 0 1 2\n"), HasSubstr("line 12"));
}

TEST(PlyErrors, NonFiniteCoordinateBinary) {
  Bytes b(binary_header(3, 0), false);
  b.put(0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, std::numeric_limits<float>::quiet_NaN(), 0.f);
  EXPECT_THROW(ply_read(b.str()), IoError);
  const std::size_t offset = binary_header(3, 0).size() + 2 * 12 + 4;  // vertex 2, y
  EXPECT_THAT(read_error(b.str()), HasSubstr("name.ply: byte " + std::to_string(offset) +
                                             ": element 'vertex' record 2: coordinate nan is not a finite float"));
  // A finite double beyond float range is not a usable coordinate either.
  Bytes d("ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
          "property double z\nend_header\n",
          true);
  d.put(1.0, 1e300, 0.0);
  EXPECT_THAT(read_error(d.str()), HasSubstr("coordinate 1e+300 is not a finite float"));
}

TEST(PlyErrors, NegativeListCount) {
  Bytes b(binary_header(3, 1, "char int"), false);
  b.put(0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f).put(std::int8_t{-3}, 0, 1, 2);
  EXPECT_THROW(ply_read(b.str()), IoError);
  EXPECT_THAT(read_error(b.str()),
              HasSubstr("name.ply: byte " + std::to_string(binary_header(3, 1, "char int").size() + 36) +
                        ": element 'face' record 0: negative list count -3"));
  EXPECT_THAT(read_error(kAsciiTriangle + "0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n"), HasSubstr("line 13"));
}

TEST(PlyErrors, AbsurdListCount) {
  Bytes b(binary_header(3, 1, "int int"), false);
  b.put(0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f).put(2000000000, 0, 1, 2);
  EXPECT_THROW(ply_read(b.str()), IoError);
  EXPECT_THAT(read_error(b.str()),
              HasSubstr("name.ply: byte " + std::to_string(binary_header(3, 1, "int int").size() + 36) +
                        ": element 'face' record 0: list count 2000000000 exceeds"));
  // In an unknown element, too.
  Bytes u("ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
          "property float z\nelement blob 1\nproperty list uint uchar data\nend_header\n",
          false);
  u.put(4000000000u, std::uint8_t{1});
  EXPECT_THAT(read_error(u.str()), HasSubstr("element 'blob' record 0: list count 4000000000 exceeds"));
  EXPECT_THAT(read_error(kAsciiTriangle + "0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n"), HasSubstr("line 13: element 'face'"));
}

TEST(PlyErrors, HeaderCountsExceedingTheDataAreRefusedBeforeAllocating) {
  // 2^60 records would exhaust memory if allocated or take forever to walk: refused from the header alone.
  const std::string huge = "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
                           "property float x\nproperty float y\nproperty float z\n"
                           "element sample 1152921504606846976\nproperty float value\nend_header\n";
  EXPECT_THROW(ply_read(huge + std::string(64, '\0')), IoError);
  EXPECT_THAT(read_error(huge + std::string(64, '\0')),
              HasSubstr("name.ply: line 7: element 'sample' declares 1152921504606846976 records"));
  EXPECT_THAT(read_error("ply\nformat binary_little_endian 1.0\nelement vertex 1152921504606846976\n"
                         "property float x\nproperty float y\nproperty float z\nend_header\n"),
              HasSubstr("name.ply: line 3: vertex count 1152921504606846976 exceeds the limit of 2^32 - 1"));
  EXPECT_THAT(read_error(binary_header(3, 1000000000) + std::string(36, '\0')),
              HasSubstr("line 7: element 'face' declares 1000000000 records"));
  std::string ascii = kAsciiTriangle;
  ascii.replace(ascii.find("vertex 3"), 8, "vertex 4000000000");
  EXPECT_THAT(read_error(ascii + "0 0 0\n"), HasSubstr("line 3: element 'vertex' declares 4000000000 records"));
  // A count that fits nowhere in 32-bit indices, with data "present" as empty records of an unknown element.
  EXPECT_THAT(read_error("ply\nformat ascii 1.0\nelement vertex 5000000000\nend_header\n"), HasSubstr("line 3"));
}

TEST(PlyErrors, BadAsciiValues) {
  EXPECT_THAT(read_error(kAsciiTriangle + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n"),
              HasSubstr("name.ply: line 11: element 'vertex' record 1: expected a float value, found 'zero'"));
  const std::string coloured = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                               "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                               "end_header\n";
  EXPECT_THAT(read_error(coloured + "0 0 0 255 300 0\n"),
              HasSubstr("line 11: element 'vertex' record 0: value 300 is out of range for type uchar"));
  EXPECT_EQ(ply_read(coloured + "0 0 0 255.0 128 0\n").colors[0], (Rgba8{255, 128, 0, 255}));
}

TEST(PlyErrors, WritingAnInvalidMeshThrows) {
  Mesh nan_mesh = test::tetrahedron();
  nan_mesh.positions[2].y() = std::numeric_limits<float>::quiet_NaN();
  MemorySink sink;
  EXPECT_THROW(write_ply(nan_mesh, sink), InvalidInput);
  WriteOptions ascii;
  ascii.ascii = true;
  EXPECT_THROW(write_ply(nan_mesh, sink, ascii), InvalidInput);
  Mesh bad_index = test::tetrahedron();
  bad_index.triangles[3][1] = 4;
  EXPECT_THROW(write_ply(bad_index, sink), InvalidInput);
  Mesh bad_colours = test::tetrahedron();
  bad_colours.colors.resize(3);
  EXPECT_THROW(write_ply(bad_colours, sink), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::io
