// The `scanpaint info` and `scanpaint convert` commands, run as a user would.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "io/mesh_io.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

using test::cli_path;
using test::run;

TEST(CliInfo, ReportsGlmark2BunnyCountsAsJson) {
  const auto r = run({cli_path(), "info", test::glmark2_bunny_path().string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["vertices"], 34835);
  EXPECT_EQ(j["faces"], 69666);
  EXPECT_EQ(j["colors"], false);
  EXPECT_GT(j["diagonal"].get<double>(), 0.0);
  EXPECT_TRUE(j.contains("boundary_edges"));
  EXPECT_TRUE(j.contains("nonmanifold_edges"));
  EXPECT_TRUE(j.contains("unreferenced_vertices"));
  EXPECT_TRUE(j.contains("load_ms"));
}

TEST(CliInfo, ReportsStanfordBunnyCounts) {
  const auto path = test::stanford_bunny_path();
  if (!path) GTEST_SKIP() << "bun_zipper not present";
  const auto r = run({cli_path(), "info", path->string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["vertices"], 35947);
  EXPECT_EQ(j["faces"], 69451);
  EXPECT_EQ(j["unreferenced_vertices"], 1113);
}

TEST(CliInfo, TextReportHasTheCounts) {
  const auto r = run({cli_path(), "info", test::glmark2_bunny_path().string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("34835"), std::string::npos);
  EXPECT_NE(r.out.find("69666"), std::string::npos);
}

TEST(CliConvert, SubdividesAndKeepsOriginalVerticesFirst) {
  test::TempDir dir;
  const auto out = (dir / "b.ply").string();
  const auto r = run({cli_path(), "convert", test::glmark2_bunny_path().string(), out, "--subdivide", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh original = read_mesh(test::glmark2_bunny_path());
  const Mesh converted = read_mesh(out);
  EXPECT_EQ(converted.face_count(), 4 * original.face_count());
  for (std::size_t v = 0; v < original.vertex_count(); ++v) ASSERT_EQ(converted.positions[v], original.positions[v]);
}

TEST(CliErrors, MalformedInputExitsNonZeroAndWritesNothing) {
  test::TempDir dir;
  {
    std::ofstream bad(dir / "bad.obj");
    bad << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
  }
  const auto out = dir / "out.ply";
  const auto r = run({cli_path(), "convert", (dir / "bad.obj").string(), out.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bad.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("line 4"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator{}), 1);
}

TEST(CliErrors, UnknownFormatAndMissingFile) {
  test::TempDir dir;
  auto r = run({cli_path(), "info", (dir / "nothing.ply").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nothing.ply"), std::string::npos);
  r = run({cli_path(), "convert", test::glmark2_bunny_path().string(), (dir / "x.fbx").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown mesh format"), std::string::npos);
  r = run({cli_path(), "info"});
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
}  // namespace scanpaint
