#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <tuple>

#include "core/errors.h"
#include "expect_io_error.h"
#include "io/formats.h"
#include "support/test_meshes.h"

namespace scanpaint::io {
namespace {

Mesh stl_parse(const std::string& bytes, const std::filesystem::path& name = "test.stl") {
  return read_stl(std::span(bytes.data(), bytes.size()), name);
}

void append_float(std::string& out, float value) {
  char bytes[4];
  std::memcpy(bytes, &value, 4);
  out.append(bytes, 4);
}

// A binary STL of the mesh's triangles as an unindexed soup, the way STL stores them.
std::string binary_stl(const Mesh& mesh, std::string header = "binary written by a test") {
  header.resize(80, '\0');
  std::string out = header;
  const auto count = static_cast<std::uint32_t>(mesh.face_count());
  out.append(reinterpret_cast<const char*>(&count), 4);
  for (const Triangle& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) append_float(out, 0.0f);  // facet normal, ignored
    for (std::uint32_t v : t)
      for (int k = 0; k < 3; ++k) append_float(out, mesh.positions[v][k]);
    out.append(2, '\0');  // attribute byte count
  }
  return out;
}

std::string ascii_stl(const Mesh& mesh) {
  std::ostringstream out;
  out.precision(9);  // enough for floats to round-trip
  out << "solid test\n";
  for (const Triangle& t : mesh.triangles) {
    out << "  facet normal 0 0 1\n    outer loop\n";
    for (std::uint32_t v : t)
      out << "      vertex " << mesh.positions[v].x() << ' ' << mesh.positions[v].y() << ' ' << mesh.positions[v].z()
          << '\n';
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid test\n";
  return out.str();
}

// Independent welding: positions in order of first appearance, looked up in a std::map.
Mesh weld_by_brute_force(const Mesh& soup_source) {
  Mesh out;
  std::map<std::tuple<float, float, float>, std::uint32_t> index;
  for (const Triangle& t : soup_source.triangles) {
    Triangle welded;
    for (int c = 0; c < 3; ++c) {
      const Vec3f& p = soup_source.positions[t[c]];
      const auto key = std::make_tuple(p.x() + 0.0f, p.y() + 0.0f, p.z() + 0.0f);
      auto [it, inserted] = index.try_emplace(key, static_cast<std::uint32_t>(out.positions.size()));
      if (inserted) out.positions.push_back(p);
      welded[c] = it->second;
    }
    out.triangles.push_back(welded);
  }
  return out;
}

TEST(Stl, BinaryIsWeldedInOrderOfFirstAppearance) {
  const Mesh tet = test::tetrahedron();
  const Mesh m = stl_parse(binary_stl(tet));
  EXPECT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.positions, tet.positions);  // the tetrahedron's faces use its vertices in index order first
  EXPECT_EQ(m.triangles, tet.triangles);
}

TEST(Stl, BinaryStartingWithSolidIsStillBinary) {
  const Mesh grid = test::grid_plane(7, 5, 0.37f, Vec3f(-1, 2, 3));
  const Mesh m = stl_parse(binary_stl(grid, "solid exported by a CAD tool"));
  const Mesh expected = weld_by_brute_force(grid);
  EXPECT_EQ(m.vertex_count(), grid.vertex_count());
  EXPECT_EQ(m.positions, expected.positions);
  EXPECT_EQ(m.triangles, expected.triangles);
}

TEST(Stl, WeldingMatchesBruteForceOnALargerMesh) {
  Mesh sphere = test::icosphere(4);
  // Reverse the faces so that the order of first appearance differs from the vertex order.
  std::reverse(sphere.triangles.begin(), sphere.triangles.end());
  const Mesh expected = weld_by_brute_force(sphere);
  for (const std::string& bytes : {binary_stl(sphere), ascii_stl(sphere)}) {
    const Mesh m = stl_parse(bytes);
    EXPECT_EQ(m.vertex_count(), sphere.vertex_count());
    EXPECT_EQ(m.positions, expected.positions);
    EXPECT_EQ(m.triangles, expected.triangles);
  }
}

TEST(Stl, NegativeAndPositiveZeroWeld) {
  Mesh soup;
  soup.positions = {{0.0f, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.0f, 0, -0.0f}};
  soup.triangles = {{0, 1, 2}, {3, 2, 1}};
  const Mesh m = stl_parse(binary_stl(soup));
  EXPECT_EQ(m.vertex_count(), 3u);
  EXPECT_EQ(m.triangles, std::vector<Triangle>({{0, 1, 2}, {0, 2, 1}}));
}

TEST(Stl, EmptyBinary) {
  const Mesh m = stl_parse(binary_stl(Mesh{}));
  EXPECT_EQ(m.vertex_count(), 0u);
  EXPECT_EQ(m.face_count(), 0u);
}

TEST(Stl, AsciiWithUppercaseKeywordsSeveralSolidsAndPolygons) {
  const std::string text =
      "solid first part\n"
      "FACET NORMAL nan nan nan\n"  // degenerate-facet normals as some writers emit them
      " OUTER LOOP\n  VERTEX 0 0 0\n  VERTEX 1 0 0\n  VERTEX 1 1 0\n ENDLOOP\nENDFACET\n"
      "endsolid first part\n"
      "solid second\r\n"
      "facet normal 0 0 1\r\n outer loop\r\n"
      "  vertex 1 1 0\r\n  vertex 0 1 0\r\n  vertex 0 0 0\r\n  vertex 0.5 -1 0\r\n"  // a quad, fanned
      " endloop\r\nendfacet\r\n"
      "endsolid second";
  const Mesh m = stl_parse(text);
  ASSERT_EQ(m.vertex_count(), 5u);
  EXPECT_EQ(m.positions[4], Vec3f(0.5f, -1, 0));
  const std::vector<Triangle> expected = {{0, 1, 2}, {2, 3, 0}, {2, 0, 4}};
  EXPECT_EQ(m.triangles, expected);
}

// Failure classes: binary errors name the byte offset, ASCII errors the line.

TEST(StlErrors, TruncatedBinary) {
  std::string bytes = binary_stl(test::tetrahedron());
  bytes.resize(bytes.size() - 7);
  EXPECT_IO_ERROR(stl_parse(bytes, "cut.stl"), "cut.stl: byte 80", "truncated binary STL", "declares 4 triangles");
  EXPECT_IO_ERROR(stl_parse(std::string(40, '\0'), "tiny.stl"), "tiny.stl: byte 40", "truncated binary STL");
  std::string longer = binary_stl(test::tetrahedron());
  longer.append(10, '\0');
  EXPECT_IO_ERROR(stl_parse(longer, "long.stl"), "long.stl: byte 80", "the file has 294 bytes");
}

TEST(StlErrors, TruncatedBinaryThatStartsWithSolid) {
  std::string bytes = binary_stl(test::tetrahedron(), "solid but binary");
  bytes.resize(bytes.size() - 50);
  EXPECT_IO_ERROR(stl_parse(bytes, "cut.stl"), "cut.stl: byte 80", "truncated binary STL");
}

TEST(StlErrors, NonFiniteBinaryCoordinate) {
  std::string bytes = binary_stl(test::tetrahedron());
  // Triangle 2, corner 1, y: after the preamble, two records, the normal, one corner and x.
  const std::size_t offset = 84 + 2 * 50 + 12 + 12 + 4;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bytes.data() + offset, &nan, 4);
  EXPECT_IO_ERROR(stl_parse(bytes, "nan.stl"), "nan.stl: byte " + std::to_string(offset), "non-finite coordinate");
}

TEST(StlErrors, NonFiniteAsciiCoordinate) {
  EXPECT_IO_ERROR(stl_parse("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 inf 0\n", "inf.stl"),
                  "inf.stl: line 5", "non-finite coordinate");
}

TEST(StlErrors, TruncatedAscii) {
  EXPECT_IO_ERROR(stl_parse("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n", "cut.stl"),
                  "cut.stl: line 6", "unexpected end of file in the facet that starts at line 2");
}

TEST(StlErrors, MalformedAscii) {
  EXPECT_IO_ERROR(stl_parse("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0x\n", "num.stl"),
                  "num.stl: line 5", "malformed number '0x'");
  EXPECT_IO_ERROR(stl_parse("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n",
                        "two.stl"),
                  "two.stl: line 6", "at least 3 vertices");
  EXPECT_IO_ERROR(stl_parse("solid s\nfacet normal 0 0 1\nouter loops\n", "kw.stl"), "kw.stl: line 3",
                  "expected 'loop', found 'loops'");
  EXPECT_IO_ERROR(stl_parse("solid s\nvertex 0 0 0\n", "top.stl"), "top.stl: line 2", "expected 'facet' or 'endsolid'");
}

}  // namespace
}  // namespace scanpaint::io
