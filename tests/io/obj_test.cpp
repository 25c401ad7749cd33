#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "expect_io_error.h"
#include "io/formats.h"
#include "support/test_meshes.h"

namespace scanpaint::io {
namespace {

Mesh obj_parse(std::string_view text, const std::filesystem::path& name = "test.obj") {
  return read_obj(std::span(text.data(), text.size()), name);
}

std::string obj_write(const Mesh& mesh) {
  MemorySink sink;
  write_obj(mesh, sink);
  return {sink.bytes().begin(), sink.bytes().end()};
}

void expect_bitwise_equal_positions(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.vertex_count(), b.vertex_count());
  for (std::size_t v = 0; v < a.vertex_count(); ++v) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(std::bit_cast<std::uint32_t>(a.positions[v][k]), std::bit_cast<std::uint32_t>(b.positions[v][k]))
          << "vertex " << v << " component " << k;
    }
  }
}

const std::vector<Triangle> kTwoTriangles = {{0, 1, 2}, {0, 2, 3}};

TEST(Obj, ParsesVerticesAndTriangles) {
  const Mesh m = obj_parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n");
  ASSERT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.positions[2], Vec3f(1, 1, 0));
  EXPECT_EQ(m.triangles, kTwoTriangles);
  EXPECT_FALSE(m.has_colors());
  EXPECT_FALSE(m.has_normals());
}

TEST(Obj, AcceptsEveryFaceIndexForm) {
  const std::string vertices =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0 0 1\n";
  for (const char* faces : {"f 1 2 3\nf 1 3 4\n", "f 1/1 2/2 3/3\nf 1/4 3/3 4/2\n",
                            "f 1//1 2//2 3//1\nf 1//2 3//2 4//1\n",
                            "f 1/1/1 2/2/2 3/3/1\nf 1/1/2 3/4/2 4/4/1\n", "f 1/1 2//2 3/3/1\nf 1 3/2 4//1\n"}) {
    const Mesh m = obj_parse(vertices + faces);
    EXPECT_EQ(m.vertex_count(), 4u) << faces;  // texture and normal indices never split vertices
    EXPECT_EQ(m.triangles, kTwoTriangles) << faces;
  }
}

TEST(Obj, NegativeIndicesAreRelativeToTheVerticesSoFar) {
  const Mesh m = obj_parse(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\n"
      "f -3 -2 -1\n"
      "v 0 1 0\nv 5 5 5\n"
      "f -5/-1 -3//-1 -2/-2/-1\n"
      "f 1 -1 -2\n");
  ASSERT_EQ(m.vertex_count(), 5u);
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {0, 4, 3}};
  EXPECT_EQ(m.triangles, expected);
}

TEST(Obj, PolygonsAreFanTriangulated) {
  const Mesh m = obj_parse("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\nf 5 4 3 2\n");
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {4, 3, 2}, {4, 2, 1}};
  EXPECT_EQ(m.triangles, expected);
}

TEST(Obj, SkipsOtherStatementsAndHandlesLayout) {
  const Mesh m = obj_parse(
      "# a comment\r\n"
      "mtllib scan.mtl\r\n"
      "o scan\r\n"
      "g part one\r\n"
      "s 1\r\n"
      "usemtl skin\r\n"
      "vn 0 0 1\r\n"
      "vt 0.5 0.5\r\n"
      "vp 0.1 0.2\r\n"
      "\t  v\t0 0 0 # trailing comment\r\n"
      "v 1 0 0\r\n"
      "v 1 1 \\\r\n 0\r\n"  // line continuation inside a vertex
      "\r\n"
      "v 0 1 0\r\n"
      "l 1 2\r\n"
      "p 3\r\n"
      "f 1 2 \\\n3\n"
      "f 1 3 4");  // last line without a newline
  ASSERT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.positions[2], Vec3f(1, 1, 0));
  EXPECT_EQ(m.triangles, kTwoTriangles);
}

TEST(Obj, KeepsUnreferencedVerticesAndForwardReferences) {
  // The face refers to vertices defined after it, and vertex 2 is used by nothing.
  const Mesh m = obj_parse("f 1 4 5\nv 0 0 0\nv 9 9 9\nv 8 8 8\nv 1 0 0\nv 0 1 0\n");
  ASSERT_EQ(m.vertex_count(), 5u);
  EXPECT_EQ(m.positions[1], Vec3f(9, 9, 9));
  EXPECT_EQ(m.positions[2], Vec3f(8, 8, 8));
  EXPECT_EQ(m.triangles, std::vector<Triangle>({{0, 3, 4}}));
}

TEST(Obj, ReadsVertexColoursAndFillsMissingOnesWithWhite) {
  const Mesh m = obj_parse("v 0 0 0\nv 1 0 0 1 0 0.5\nv 1 1 0 0 1 0.25\nv 0 1 0 1\nf 1 2 3\n");
  ASSERT_TRUE(m.has_colors());
  ASSERT_EQ(m.colors.size(), 4u);
  EXPECT_EQ(m.colors[0], kDefaultColor);
  EXPECT_EQ(m.colors[1], (Rgba8{255, 0, 128, 255}));
  EXPECT_EQ(m.colors[2], (Rgba8{0, 255, 64, 255}));
  EXPECT_EQ(m.colors[3], kDefaultColor);  // x y z w: the fourth number is a weight, not a colour
  EXPECT_EQ(m.positions[3], Vec3f(0, 1, 0));
}

TEST(Obj, NumberSyntax) {
  const Mesh m = obj_parse("v +1.5 -.25 3.\nv 1e3 -2E-2 7\nv 1e-50 -1e-5000 1e-40\n");
  ASSERT_EQ(m.vertex_count(), 3u);
  EXPECT_EQ(m.positions[0], Vec3f(1.5f, -0.25f, 3.0f));
  EXPECT_EQ(m.positions[1], Vec3f(1000.0f, -0.02f, 7.0f));
  EXPECT_EQ(m.positions[2], Vec3f(0.0f, 0.0f, 1e-40f));  // underflow is zero, or subnormal when it fits
}

TEST(Obj, WritesVerticesColoursAndFaces) {
  Mesh m;
  m.positions = {{0.5f, -1, 2}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  EXPECT_EQ(obj_write(m).substr(obj_write(m).find('\n') + 1), "v 0.5 -1 2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  m.colors = {{255, 0, 128, 255}, {0, 0, 0, 255}, {1, 2, 3, 4}};
  EXPECT_EQ(obj_write(m).substr(obj_write(m).find('\n') + 1),
            "v 0.5 -1 2 1 0 0.502\nv 1 0 0 0 0 0\nv 0 1 0 0.0039 0.0078 0.0118\nf 1 2 3\n");
}

TEST(Obj, RoundTripIsExact) {
  Mesh m = test::icosphere(3);
  std::mt19937 rng(7);
  // Arbitrary float bit patterns (finite), so every digit of the shortest representation matters.
  std::uniform_int_distribution<std::uint32_t> bits;
  for (auto& p : m.positions) {
    for (int k = 0; k < 3; ++k) {
      float value;
      do value = std::bit_cast<float>(bits(rng));
      while (!std::isfinite(value));
      p[k] = value;
    }
  }
  m.positions.push_back({1e-45f, -0.0f, 3.4028235e38f});  // subnormal, negative zero, largest float
  m.positions.push_back({0.1f, 1.0f / 3.0f, -2.0f / 7.0f});
  test::randomize_colors(m, 3);
  for (auto& c : m.colors) c.a = 255;  // OBJ has no alpha
  const Mesh back = obj_parse(obj_write(m));
  expect_bitwise_equal_positions(m, back);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_EQ(back.colors, m.colors);
  EXPECT_EQ(back.vertex_count(), m.vertex_count());
}

TEST(Obj, EveryColourByteRoundTrips) {
  Mesh m;
  for (int i = 0; i < 256; ++i) {
    m.positions.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
    const auto b = static_cast<std::uint8_t>(i);
    m.colors.push_back({b, static_cast<std::uint8_t>(255 - i), b, 255});
  }
  EXPECT_EQ(obj_parse(obj_write(m)).colors, m.colors);
}

TEST(Obj, RoundTripWithoutColoursOrFaces) {
  Mesh m;
  m.positions = {{1, 2, 3}, {4, 5, 6}};
  const Mesh back = obj_parse(obj_write(m));
  expect_bitwise_equal_positions(m, back);
  EXPECT_FALSE(back.has_colors());
  EXPECT_EQ(back.face_count(), 0u);
  EXPECT_EQ(obj_parse("").vertex_count(), 0u);
}

// Failure classes: each names the file and the line.

TEST(ObjErrors, IndexZero) {
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "zero.obj"), "zero.obj: line 4", "index 0");
}

TEST(ObjErrors, IndexOutOfRange) {
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\nf 1 2 4\nf 1 2 3\n", "range.obj"), "range.obj: line 6",
                  "index 4 out of range (3 vertices)");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", "relative.obj"), "relative.obj: line 3",
                  "relative face index -3 out of range");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nf 1 1 99999999999\n", "huge.obj"), "huge.obj: line 2", "out of range");
}

TEST(ObjErrors, NonFiniteCoordinate) {
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1 nan 0\n", "nan.obj"), "nan.obj: line 2", "non-finite coordinate 'nan'");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\n# c\nv 1 0 -inf\n", "inf.obj"), "inf.obj: line 3", "non-finite");
  EXPECT_IO_ERROR(obj_parse("v 1e39 0 0\n", "big.obj"), "big.obj: line 1", "beyond the float range");
}

TEST(ObjErrors, MalformedNumber) {
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1,5 0 0\n", "comma.obj"), "comma.obj: line 2", "malformed number '1,5'");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0x\n", "hex.obj"), "hex.obj: line 1", "malformed number");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x3\n", "index.obj"), "index.obj: line 4",
                  "malformed face index 'x3'");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2/a 3\n", "vt.obj"), "vt.obj: line 4", "malformed face index");
  EXPECT_IO_ERROR(obj_parse("v 0 0\n", "short.obj"), "short.obj: line 1", "needs x y z");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0 1 1\n", "five.obj"), "five.obj: line 1", "5 numbers");
}

TEST(ObjErrors, FaceWithFewerThanThreeVertices) {
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nv 1 0 0\nf 1 2\n", "edge.obj"), "edge.obj: line 3", "at least 3 vertices");
  EXPECT_IO_ERROR(obj_parse("v 0 0 0\nf\n", "empty.obj"), "empty.obj: line 2", "at least 3 vertices");
}

TEST(ObjErrors, ColourOutsideUnitRange) {
  EXPECT_IO_ERROR(obj_parse("v 0 0 0 255 0 0\n", "colour.obj"), "colour.obj: line 1", "outside [0, 1]");
}

// The glmark2 bunny, checked against an independent line-by-line parse with strtof.
TEST(Obj, ReadsTheGlmark2Bunny) {
  const std::filesystem::path path = test::glmark2_bunny_path();
  std::ifstream file(path, std::ios::binary);
  ASSERT_TRUE(file) << path << " is missing (package glmark2-data)";
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const Mesh m = read_obj(std::span(bytes.data(), bytes.size()), path);
  EXPECT_EQ(m.vertex_count(), 34835u);
  EXPECT_EQ(m.face_count(), 69666u);

  std::vector<Vec3f> positions;
  std::vector<Triangle> triangles;
  std::istringstream lines(bytes);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream in(line);
    std::string keyword;
    in >> keyword;
    if (keyword == "v") {
      std::string x, y, z;
      in >> x >> y >> z;
      positions.emplace_back(std::strtof(x.c_str(), nullptr), std::strtof(y.c_str(), nullptr),
                             std::strtof(z.c_str(), nullptr));
    } else if (keyword == "f") {
      std::uint32_t a, b, c;
      in >> a >> b >> c;
      triangles.push_back({a - 1, b - 1, c - 1});
    }
  }
  ASSERT_EQ(positions.size(), m.vertex_count());
  for (std::size_t v = 0; v < positions.size(); ++v) ASSERT_EQ(m.positions[v], positions[v]) << "vertex " << v;
  EXPECT_EQ(m.triangles, triangles);
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

// bun_zipper keeps its 1,113 unreferenced vertices, in place, through an OBJ round trip.
TEST(Obj, StanfordBunnyWhenPresent) {
  const auto path = test::stanford_bunny_path();
  if (!path) GTEST_SKIP() << "../shared/data/stanford-bunny.obj is not present";
  const std::string bytes = read_file(*path);
  const Mesh m = read_obj(std::span(bytes.data(), bytes.size()), *path);
  EXPECT_EQ(m.vertex_count(), 35947u);
  EXPECT_EQ(m.face_count(), 69451u);
  EXPECT_EQ(count_unreferenced_vertices(m), 1113u);
  const Mesh back = obj_parse(obj_write(m));
  expect_bitwise_equal_positions(m, back);
  EXPECT_EQ(back.triangles, m.triangles);
}

}  // namespace
}  // namespace scanpaint::io
