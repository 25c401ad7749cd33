// `scanpaint atlas`, run as a user would.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "atlas/bake.h"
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
  io::write_mesh(sphere, dir / "in.ply");
  const auto r = run({cli_path(), "atlas", (dir / "in.ply").string(), (dir / "out.ply").string(), "--texel-size", "0.02"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("charts in"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("L2 stretch"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("baked the vertex colours"), std::string::npos) << r.out;
  const Mesh out = io::read_mesh(dir / "out.ply");
  EXPECT_EQ(out.positions, sphere.positions);
  EXPECT_EQ(out.triangles, sphere.triangles);
  EXPECT_EQ(out.colors, sphere.colors);
  ASSERT_TRUE(out.has_uvs());
  EXPECT_EQ(out.uv_triangles.size(), out.face_count());
  // The texture written beside the PLY gives the colours back (least squares, within 2 levels).
  ASSERT_TRUE(out.has_textures());
  EXPECT_TRUE(std::filesystem::exists(dir / "out_texture.png"));
  const std::vector<Rgba8> back = atlas::vertex_colors_from_texture(out);
  int worst = 0;
  for (std::size_t v = 0; v < back.size(); ++v)
    worst = std::max({worst, std::abs(back[v].r - sphere.colors[v].r), std::abs(back[v].g - sphere.colors[v].g),
                      std::abs(back[v].b - sphere.colors[v].b)});
  EXPECT_LE(worst, 2);
}

TEST(CliAtlas, MovesAnInputTextureToTheNewAtlas) {
  test::TempDir dir;
  Mesh sphere = test::icosphere(2);
  test::randomize_colors(sphere, 4);
  io::write_mesh(sphere, dir / "in.ply");
  ASSERT_EQ(run({cli_path(), "atlas", (dir / "in.ply").string(), (dir / "a.obj").string(), "--texel-size", "0.02"}).exit_code, 0);
  // a.obj has a texture and no vertex colours that OBJ's reader would prefer: re-atlas it at another size.
  const auto r = run({cli_path(), "atlas", (dir / "a.obj").string(), (dir / "b.glb").string(), "--texel-size", "0.015",
                      "--gutter", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("baked the input's texture"), std::string::npos) << r.out;
  const Mesh b = io::read_mesh(dir / "b.glb");
  ASSERT_TRUE(b.has_textures());
  ASSERT_EQ(b.vertex_count(), sphere.vertex_count());
  const std::vector<Rgba8> back = atlas::vertex_colors_from_texture(b);
  // Resampled bilinearly from one atlas into another: close to the colours, not exact at chart edges.
  double mean = 0;
  for (std::size_t v = 0; v < back.size(); ++v)
    mean += std::abs(back[v].r - sphere.colors[v].r) + std::abs(back[v].g - sphere.colors[v].g) +
            std::abs(back[v].b - sphere.colors[v].b);
  mean /= 3.0 * static_cast<double>(back.size());
  EXPECT_LT(mean, 6.0);
}

TEST(CliAtlas, RefusesBadTexelSizesAndLeavesNoOutput) {
  test::TempDir dir;
  io::write_mesh(test::icosphere(1), dir / "in.ply");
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
