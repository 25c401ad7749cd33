#include "registration/pairs_csv.h"

#include <gtest/gtest.h>

#include "core/errors.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::registration {
namespace {

void expect_error_at_line(const std::string& text, std::uint64_t line, const std::string& needle) {
  const Mesh tet = test::tetrahedron();
  try {
    parse_pairs_csv(text, tet, "PAIRS.csv");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("PAIRS.csv"), std::string::npos) << e.what();
    if (line > 0) {
      ASSERT_TRUE(e.where().line) << e.what();
      EXPECT_EQ(*e.where().line, line) << e.what();
    }
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PairsCsv, VertexFormLooksUpMeshVertices) {
  const Mesh tet = test::tetrahedron();
  const auto pairs = parse_pairs_csv("vertex,tx,ty,tz\n2, 10, 20.5, -3\r\n0,1e1,2,3\n", tet, "PAIRS.csv");
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].mesh, tet.positions[2].cast<double>());
  EXPECT_EQ(pairs[0].tracker, Vec3d(10, 20.5, -3));
  EXPECT_EQ(pairs[1].mesh, tet.positions[0].cast<double>());
  EXPECT_EQ(pairs[1].tracker, Vec3d(10, 2, 3));
}

TEST(PairsCsv, PointFormReadsBothPoints) {
  const Mesh tet = test::tetrahedron();
  const auto pairs =
      parse_pairs_csv("# measured 2024-05-01\nMX, MY, MZ, TX, TY, TZ\n\n0.1,0.2,0.3,4,5,6\n# done\n", tet, "PAIRS.csv");
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].mesh, Vec3d(0.1, 0.2, 0.3));
  EXPECT_EQ(pairs[0].tracker, Vec3d(4, 5, 6));
}

TEST(PairsCsv, ErrorsNameFileAndLine) {
  expect_error_at_line("", 0, "header");
  expect_error_at_line("x,y,z\n1,2,3\n", 1, "header");
  expect_error_at_line("vertex,tx,ty,tz\n1,2,3\n", 2, "4 comma-separated fields");
  expect_error_at_line("vertex,tx,ty,tz\n0,1,2,3\n1,2,3,4,5\n", 3, "found 5");
  expect_error_at_line("vertex,tx,ty,tz\n4,1,2,3\n", 2, "vertex index 4 out of range (4 vertices)");
  expect_error_at_line("vertex,tx,ty,tz\n-1,1,2,3\n", 2, "vertex index");
  expect_error_at_line("vertex,tx,ty,tz\n1.5,1,2,3\n", 2, "vertex index");
  expect_error_at_line("vertex,tx,ty,tz\n1,abc,2,3\n", 2, "field 2 'abc' is not a number");
  expect_error_at_line("vertex,tx,ty,tz\n1,,2,3\n", 2, "not a number");
  expect_error_at_line("vertex,tx,ty,tz\n1,2x,2,3\n", 2, "not a number");
  expect_error_at_line("mx,my,mz,tx,ty,tz\n0,0,0,1,2,inf\n", 2, "not finite");
  expect_error_at_line("mx,my,mz,tx,ty,tz\n0,0,nan,1,2,3\n", 2, "not finite");
}

TEST(PairsCsv, ReadsFromFile) {
  const test::TempDir dir;
  const Mesh tet = test::tetrahedron();
  EXPECT_THROW(read_pairs_csv(dir / "missing.csv", tet), IoError);
  {
    std::FILE* f = std::fopen((dir / "p.csv").c_str(), "w");
    std::fputs("vertex,tx,ty,tz\n1,1,2,3\n", f);
    std::fclose(f);
  }
  EXPECT_EQ(read_pairs_csv(dir / "p.csv", tet).size(), 1u);
}

}  // namespace
}  // namespace scanpaint::registration
