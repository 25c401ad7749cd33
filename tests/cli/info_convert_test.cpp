// The `scanpaint info` and `scanpaint convert` commands, run as a user would.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "io/mesh_io.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "support/textured_meshes.h"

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
  const Mesh original = io::read_mesh(test::glmark2_bunny_path());
  const Mesh converted = io::read_mesh(out);
  EXPECT_EQ(converted.face_count(), 4 * original.face_count());
  for (std::size_t v = 0; v < original.vertex_count(); ++v) ASSERT_EQ(converted.positions[v], original.positions[v]);
}

// The print formats: a coloured PLY converted to 3MF, VRML and STL; each says what it leaves out, and a
// print format is not taken for an input.
TEST(CliConvert, WritesThePrintFormats) {
  test::TempDir dir;
  const auto in = (dir / "c.ply").string();
  {
    std::ofstream f(in);
    f << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\n"
         "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
         "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n";
  }
  for (const char* name : {"c.3mf", "c.wrl", "c.stl"}) {
    const auto out = (dir / name).string();
    const auto r = run({cli_path(), "convert", in, out});
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    EXPECT_NE(r.out.find("note:"), std::string::npos) << r.out;
    EXPECT_GT(std::filesystem::file_size(out), 84u);
  }
  // STL comes back as the same triangle.
  const Mesh stl = io::read_mesh(dir / "c.stl");
  EXPECT_EQ(stl.face_count(), 1u);
  EXPECT_EQ(stl.positions[stl.triangles[0][1]], Vec3f(1, 0, 0));
  auto r = run({cli_path(), "convert", in, (dir / "t.3mf").string(), "--triangle-colors"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = run({cli_path(), "convert", in, (dir / "t.ply").string(), "--triangle-colors"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--triangle-colors"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "t.ply"));
  r = run({cli_path(), "convert", (dir / "c.3mf").string(), (dir / "back.ply").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("does not read"), std::string::npos) << r.err;
}

// A double PLY at UTM-like coordinates: info reports the shift; convert (with subdivision too) writes the
// file's coordinates back, not the shifted ones.
TEST(CliInfo, ReportsTheGlobalShiftAndConvertWritesItBack) {
  test::TempDir dir;
  const auto in = (dir / "survey.ply").string();
  {
    std::ofstream f(in);
    f << "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
         "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
         "500000.12 4500000.34 100.5\n500000.13 4500000.34 100.5\n500000.12 4500000.35 100.5\n3 0 1 2\n";
  }
  auto r = run({cli_path(), "info", in, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["global_shift"], nlohmann::json::array({500000.0, 4500000.0, 101.0}));
  r = run({cli_path(), "info", in});
  EXPECT_NE(r.out.find("global shift:"), std::string::npos) << r.out;
  for (const char* extra : {"", "--subdivide"}) {
    const auto out = (dir / "out.ply").string();
    r = std::string(extra).empty() ? run({cli_path(), "convert", in, out}) : run({cli_path(), "convert", in, out, extra, "1"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Mesh back = io::read_mesh(out);
    ASSERT_GE(back.source_positions.size(), 3u);
    EXPECT_EQ(back.source_positions[1], Vec3d(500000.13, 4500000.34, 100.5)) << extra;
  }
}

// --weld merges corners split by the exporter; without it the file's vertices are kept as they are.
TEST(CliConvert, WeldMergesSplitCorners) {
  test::TempDir dir;
  const auto in = (dir / "split.obj").string();
  {
    std::ofstream f(in);
    f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 4 5 6\n";
  }
  auto r = run({cli_path(), "info", in, "--json", "--weld"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["vertices"], 4);
  const auto out = (dir / "welded.ply").string();
  r = run({cli_path(), "convert", in, out, "--weld"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh welded = io::read_mesh(out);
  EXPECT_EQ(welded.vertex_count(), 4u);
  EXPECT_EQ(welded.triangles, (std::vector<Triangle>{{0, 1, 2}, {1, 3, 2}}));
  r = run({cli_path(), "convert", in, out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(io::read_mesh(out).vertex_count(), 6u);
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

namespace scanpaint {
namespace {

// A cube of six separate atlas squares: every vertex is on a seam, the 12 cube edges are seams and the 6
// square diagonals are not.
TEST(CliInfo, ReportsTextureCoordinatesSeamsAndTextures) {
  test::TempDir dir;
  io::write_mesh(test::textured_cube(), dir / "cube.obj");
  const auto r = test::run({test::cli_path(), "info", (dir / "cube.obj").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["vertices"], 8);
  EXPECT_EQ(j["texture_coordinates"], 24);
  EXPECT_EQ(j["uv_seam_vertices"], 8);
  EXPECT_EQ(j["uv_seam_edges"], 12);
  ASSERT_EQ(j["textures"].size(), 2u);
  EXPECT_EQ(j["textures"][1]["width"], 5);
  EXPECT_EQ(j["textures"][1]["faces"], 6);
  const auto text = test::run({test::cli_path(), "info", (dir / "cube.obj").string()});
  EXPECT_NE(text.out.find("UV seams: 8 vertices, 12 edges"), std::string::npos) << text.out;

  // The image gone: a warning naming it, the mesh and its UVs still there.
  std::filesystem::remove(dir / "cube_texture0.png");
  const auto missing = test::run({test::cli_path(), "info", (dir / "cube.obj").string(), "--json"});
  ASSERT_EQ(missing.exit_code, 0) << missing.err;
  EXPECT_NE(missing.err.find("warning"), std::string::npos) << missing.err;
  EXPECT_NE(missing.err.find("cube_texture0.png"), std::string::npos) << missing.err;
  EXPECT_EQ(nlohmann::json::parse(missing.out)["texture_coordinates"], 24);
}

TEST(CliConvert, KeepsTexturesThroughGlbAndPly) {
  test::TempDir dir;
  const Mesh cube = test::textured_cube();
  io::write_mesh(cube, dir / "cube.obj");
  for (const char* target : {"cube.glb", "cube.ply"}) {
    const auto r = test::run({test::cli_path(), "convert", (dir / "cube.obj").string(), (dir / target).string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Mesh back = io::read_mesh(dir / target);
    ASSERT_EQ(back.vertex_count(), 8u);
    ASSERT_EQ(back.textures.size(), 2u) << target;
    EXPECT_TRUE(back.textures[1].texels == cube.textures[1].texels) << target;
    for (std::size_t f = 0; f < cube.face_count(); ++f)
      for (std::size_t k = 0; k < 3; ++k) ASSERT_EQ(test::corner_uv(back, f, k), test::corner_uv(cube, f, k)) << target;
  }
}

}  // namespace
}  // namespace scanpaint
