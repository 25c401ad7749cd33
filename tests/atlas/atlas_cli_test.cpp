// `scanpaint atlas`, run as a user would.

#include <gtest/gtest.h>

#include <filesystem>

#include "io/mesh_io.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

using test::cli_path;
using test::run;

TEST(CliAtlas, WritesTheMeshWithTheSameVerticesAndReportsTheAtlas) {
  test::TempDir dir;
  Mesh sphere = test::icosphere(2);
  test::randomize_colors(sphere, 3);
  write_mesh(sphere, dir / "in.ply");
  const auto r = run({cli_path(), "atlas", (dir / "in.ply").string(), (dir / "out.ply").string(), "--texel-size", "0.02"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("charts in"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("L2 stretch"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("baked the vertex colours"), std::string::npos) << r.out;
  const Mesh out = read_mesh(dir / "out.ply");
  EXPECT_EQ(out.positions, sphere.positions);
  EXPECT_EQ(out.triangles, sphere.triangles);
  EXPECT_EQ(out.colors, sphere.colors);
  if (out.has_uvs()) {
    EXPECT_EQ(out.uv_triangles.size(), out.face_count());
  }
}

TEST(CliAtlas, RefusesBadTexelSizesAndLeavesNoOutput) {
  test::TempDir dir;
  write_mesh(test::icosphere(1), dir / "in.ply");
  for (const std::string bad : {"0", "-1", "nan", "1e-9"}) {
    const auto r = run({cli_path(), "atlas", (dir / "in.ply").string(), (dir / "out.obj").string(), "--texel-size", bad});
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_FALSE(r.err.empty()) << bad;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.obj")) << bad;
  }
  const auto r = run({cli_path(), "atlas", (dir / "in.ply").string(), (dir / "out.xyz").string(), "--texel-size", "0.1"});
  EXPECT_EQ(r.exit_code, 1);
  const auto missing = run({cli_path(), "atlas", (dir / "none.ply").string(), (dir / "out.obj").string(), "--texel-size", "0.1"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("none.ply"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace scanpaint
