#include <gtest/gtest.h>

#include <bit>
#include <random>
#include <string>

#include "core/errors.h"
#include "expect_io_error.h"
#include "io/formats.h"
#include "support/test_meshes.h"

namespace scanpaint::io {
namespace {

Mesh off_parse(std::string_view text, const std::filesystem::path& name = "test.off") {
  return read_off(std::span(text.data(), text.size()), name);
}

std::string off_write(const Mesh& mesh) {
  MemorySink sink;
  write_off(mesh, sink);
  return {sink.bytes().begin(), sink.bytes().end()};
}

const std::vector<Triangle> kQuad = {{0, 1, 2}, {0, 2, 3}};

TEST(Off, ParsesPlainOffWithCommentsAndPolygons) {
  const Mesh m = off_parse(
      "OFF # keyword\n"
      "# a comment line\n"
      "\n"
      "5 2 0\n"
      "0 0 0\n"
      "1 0 0   # comment after a vertex\n"
      "1 1 0\n"
      "\t0 1 0\r\n"
      "7 7 7\n"  // unreferenced
      "4 0 1 2 3 255 0 0\n"  // the face colour is ignored
      "3 3 2 1\n");
  ASSERT_EQ(m.vertex_count(), 5u);
  EXPECT_EQ(m.positions[3], Vec3f(0, 1, 0));
  EXPECT_EQ(m.positions[4], Vec3f(7, 7, 7));
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {3, 2, 1}};
  EXPECT_EQ(m.triangles, expected);
  EXPECT_FALSE(m.has_colors());
}

TEST(Off, AcceptsCountsOnTheKeywordLineNoEdgeCountAndNoKeyword) {
  const std::string body = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  EXPECT_EQ(off_parse("OFF 4 1 4\n" + body).triangles, kQuad);
  EXPECT_EQ(off_parse("OFF\n4 1\n" + body).triangles, kQuad);
  EXPECT_EQ(off_parse("4 1 0\n" + body).triangles, kQuad);
}

// CGAL's sample files put comments right after numbers.
TEST(Off, CommentRightAfterANumber) {
  const Mesh m = off_parse(
      "OFF#cgal\n"
      "4 1 0#counts\n"
      "0 0 0\n1 0 0#red\n1 1 0 # spaced\n0 1 0#\n"
      "4 0 1 2 3#quad\n");
  ASSERT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.positions[1], Vec3f(1, 0, 0));
  EXPECT_EQ(m.triangles, kQuad);
  const Mesh colored = off_parse("COFF\n4 1 0\n0 0 0 255 0 0#red\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  ASSERT_TRUE(colored.has_colors());
  EXPECT_EQ(colored.colors[0], (Rgba8{255, 0, 0, 255}));
}

TEST(Off, WrittenOnOneLine) {
  EXPECT_EQ(off_parse("OFF 4 1 0 0 0 0 1 0 0 1 1 0 0 1 0 4 0 1 2 3").triangles, kQuad);
  const Mesh m = off_parse("OFF 4 2 0  0 0 0  1 0 0  1 1 0  0 1 0  3 0 1 2  3 0 2 3\n");
  EXPECT_EQ(m.positions[2], Vec3f(1, 1, 0));
  EXPECT_EQ(m.triangles, kQuad);
  // Records may then span lines, with comments between them.
  EXPECT_EQ(off_parse("4 1 0 0 0 0 1 0\n0 # split\n1 1 0 0 1 0 4\n0 1 2 3\n").triangles, kQuad);
  const Mesh colored = off_parse("COFF 3 1 0 0 0 0 255 0 0 255 1 0 0 0 255 0 128 0 1 0 0 0 255 255 3 0 1 2");
  ASSERT_TRUE(colored.has_colors());
  EXPECT_EQ(colored.colors[1], (Rgba8{0, 255, 0, 128}));
  EXPECT_IO_ERROR(off_parse("OFF 3 1 0 0 0 0 1 0 0 0 1 0 3 0 1 2 9", "extra.off"), "extra.off: line 1",
                  "after the last face");
  EXPECT_IO_ERROR(off_parse("OFF 3 1 0 0.0 0.0 0.0 1.0 0 0 0 1 0 3 0 1", "short.off"), "short.off: line 1",
                  "unexpected end of file");
}

TEST(Off, ReadsIntegerAndFloatColours) {
  const Mesh m = off_parse(
      "COFF\n4 1 0\n"
      "0 0 0 255 0 128\n"          // ints, three components: opaque
      "1 0 0 10 20 30 40\n"        // ints with alpha
      "1 1 0 1.0 0.0 0.5\n"        // floats in [0, 1]
      "0 1 0 0.25 1 0 0.5\n"       // one float component makes the colour float
      "4 0 1 2 3\n");
  ASSERT_TRUE(m.has_colors());
  EXPECT_EQ(m.colors[0], (Rgba8{255, 0, 128, 255}));
  EXPECT_EQ(m.colors[1], (Rgba8{10, 20, 30, 40}));
  EXPECT_EQ(m.colors[2], (Rgba8{255, 0, 128, 255}));
  EXPECT_EQ(m.colors[3], (Rgba8{64, 255, 0, 128}));
}

TEST(Off, VerticesWithoutColourAreWhite) {
  const Mesh m = off_parse("COFF\n3 1 0\n0 0 0\n1 0 0 1 2 3\n0 1 0\n3 0 1 2\n");
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[0], kDefaultColor);
  EXPECT_EQ(m.colors[1], (Rgba8{1, 2, 3, 255}));
  EXPECT_EQ(m.colors[2], kDefaultColor);
}

TEST(Off, ReadsNormalsAndTextureCoordinateVariants) {
  const Mesh n = off_parse("NOFF\n3 1 0\n0 0 0 0 0 2\n1 0 0 0 0 1\n0 1 0 0 3 4\n3 0 1 2\n");
  ASSERT_TRUE(n.has_normals());
  EXPECT_EQ(n.normals[0], Vec3f(0, 0, 1));
  EXPECT_EQ(n.normals[2], Vec3f(0, 0.6f, 0.8f));
  EXPECT_FALSE(n.has_colors());

  const Mesh cn = off_parse("CNOFF\n3 1 0\n0 0 0 0 0 1 9 8 7 6\n1 0 0 0 0 1 1 1 1\n0 1 0 0 0 1 0 0 0\n3 0 1 2\n");
  ASSERT_TRUE(cn.has_colors());
  EXPECT_EQ(cn.colors[0], (Rgba8{9, 8, 7, 6}));
  EXPECT_EQ(cn.positions[1], Vec3f(1, 0, 0));

  const Mesh st = off_parse("STOFF\n3 1 0\n0 0 0 0.5 0.5\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n");
  EXPECT_EQ(st.vertex_count(), 3u);
  EXPECT_FALSE(st.has_colors());
}

TEST(Off, WritesOffOrCoffDependingOnColours) {
  Mesh m;
  m.positions = {{0.5f, -1, 2}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  EXPECT_EQ(off_write(m), "OFF\n3 1 0\n0.5 -1 2\n1 0 0\n0 1 0\n3 0 1 2\n");
  m.colors = {{255, 0, 128, 255}, {0, 0, 0, 0}, {1, 2, 3, 4}};
  EXPECT_EQ(off_write(m), "COFF\n3 1 0\n0.5 -1 2 255 0 128 255\n1 0 0 0 0 0 0\n0 1 0 1 2 3 4\n3 0 1 2\n");
}

TEST(Off, RoundTripIsExact) {
  Mesh m = test::icosphere(3);
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::uint32_t> bits;
  for (auto& p : m.positions) {
    for (int k = 0; k < 3; ++k) {
      float value;
      do value = std::bit_cast<float>(bits(rng));
      while (!std::isfinite(value));
      p[k] = value;
    }
  }
  m.positions.push_back({0.1f, 1e-45f, -0.0f});  // unreferenced
  test::randomize_colors(m, 9);
  for (bool with_colours : {true, false}) {
    Mesh source = m;
    if (!with_colours) source.colors.clear();
    const Mesh back = off_parse(off_write(source));
    ASSERT_EQ(back.vertex_count(), source.vertex_count());
    for (std::size_t v = 0; v < source.vertex_count(); ++v) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(std::bit_cast<std::uint32_t>(back.positions[v][k]),
                  std::bit_cast<std::uint32_t>(source.positions[v][k]));
      }
    }
    EXPECT_EQ(back.triangles, source.triangles);
    EXPECT_EQ(back.colors, source.colors);  // alpha included
  }
}

TEST(Off, EmptyMesh) {
  const Mesh back = off_parse(off_write(Mesh{}));
  EXPECT_EQ(back.vertex_count(), 0u);
  EXPECT_EQ(back.face_count(), 0u);
}

// Failure classes: each names the file and the line.

TEST(OffErrors, CountsThatExceedTheDataAreRefusedBeforeAllocating) {
  EXPECT_IO_ERROR(off_parse("OFF\n# counts\n4000000000 1 0\n0 0 0\n", "absurd.off"), "absurd.off: line 3",
                  "header declares 4000000000 vertices");
  EXPECT_IO_ERROR(off_parse("OFF\n3 18446744073709551615 0\n0 0 0\n1 0 0\n0 1 0\n", "faces.off"), "faces.off: line 2",
                  "more than the");
  EXPECT_IO_ERROR(off_parse("OFF\n3 99999999999999999999999 0\n", "overflow.off"), "overflow.off: line 2",
                  "malformed face count");
}

TEST(OffErrors, TruncatedData) {
  EXPECT_IO_ERROR(off_parse("OFF\n2 0 0\n0.0000000000 0.0000000000 0.0000000000\n", "short.off"), "short.off: line 4",
                  "unexpected end of file after 1 of 2 vertices");
  EXPECT_IO_ERROR(off_parse("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# a long comment\n", "faces.off"),
                  "faces.off: line 8",
                  "after 1 of 2 faces");
  EXPECT_IO_ERROR(off_parse("OFF\n", "header.off"), "header.off", "unexpected end of file in the header");
  EXPECT_IO_ERROR(off_parse("OFF\n3 1 0\n0.0 0.0\n1.0 0.0 0.0\n0.0 1.0 0.0\n3 0 1 2\n", "coords.off"), "coords.off: line 3",
                  "expected z");
}

TEST(OffErrors, IndexOutOfRange) {
  EXPECT_IO_ERROR(off_parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "range.off"), "range.off: line 6",
                  "face index 3 out of range (3 vertices)");
  EXPECT_IO_ERROR(off_parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "negative.off"), "negative.off: line 6",
                  "malformed face index '-1'");
}

TEST(OffErrors, NonFiniteCoordinate) {
  EXPECT_IO_ERROR(off_parse("OFF\n3 0 0\n0 0 0\n1 NaN 0\n0 1 0\n", "nan.off"), "nan.off: line 4", "non-finite");
}

TEST(OffErrors, MalformedNumber) {
  EXPECT_IO_ERROR(off_parse("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0.5.5\n", "bad.off"), "bad.off: line 5",
                  "malformed number '0.5.5'");
  EXPECT_IO_ERROR(off_parse("OFF\nthree 0 0\n", "count.off"), "count.off: line 2", "malformed vertex count");
}

TEST(OffErrors, BadColour) {
  EXPECT_IO_ERROR(off_parse("COFF\n1 0 0\n0 0 0 256 0 0\n", "int.off"), "int.off: line 3", "outside 0..255");
  EXPECT_IO_ERROR(off_parse("COFF\n1 0 0\n0 0 0 1.5 0 0\n", "float.off"), "float.off: line 3", "outside [0, 1]");
  EXPECT_IO_ERROR(off_parse("COFF\n1 0 0\n0 0 0 1 0\n", "two.off"), "two.off: line 3", "3 or 4 components");
}

TEST(OffErrors, FaceWithFewerThanThreeVertices) {
  EXPECT_IO_ERROR(off_parse("OFF\n3 1 0\n0.0 0.0 0.0\n1.0 0.0 0.0\n0.0 1.0 0.0\n2 0 1\n", "edge.off"), "edge.off: line 6",
                  "at least 3 vertices");
  EXPECT_IO_ERROR(off_parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "missing.off"), "missing.off: line 6",
                  "face declares 4 vertices but the line has 3");
}

TEST(OffErrors, UnsupportedVariants) {
  EXPECT_IO_ERROR(off_parse("OFF BINARY\n", "binary.off"), "binary.off: line 1", "binary OFF");
  EXPECT_IO_ERROR(off_parse("4OFF\n1 0 0\n0 0 0 1\n", "4d.off"), "4d.off: line 1", "unsupported OFF variant");
}

}  // namespace
}  // namespace scanpaint::io
