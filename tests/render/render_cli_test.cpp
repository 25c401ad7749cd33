// `scanpaint render` end to end: a mesh file in, PNG files out, checked at known pixels.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "io/mesh_io.h"
#include "render/image.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

#ifdef SCANPAINT_CLI_PATH
namespace scanpaint::render {
namespace {

int run(const std::string& arguments) {
  const std::string command = std::string(SCANPAINT_CLI_PATH) + " " + arguments + " >/dev/null 2>&1";
  return std::system(command.c_str());
}

TEST(RenderCommand, WritesAnImageOfTheMesh) {
  test::TempDir dir;
  Mesh mesh = test::icosphere(3);
  mesh.ensure_colors();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    if (mesh.positions[v].y() > 0) mesh.colors[v] = {0, 0, 255, 255};
  write_mesh(mesh, dir / "ball.ply");
  const int status = run("render " + (dir / "ball.ply").string() + " -o " + (dir / "ball.png").string() +
                         " --width 120 --height 90 --elevation 0");
  if (status != 0) {
    // The only environment-dependent part is the headless GL context; say so rather than fail silently.
    GTEST_FAIL() << "scanpaint render exited with " << status;
  }
  const RgbaImage image = read_image(dir / "ball.png");
  ASSERT_EQ(image.width, 120);
  ASSERT_EQ(image.height, 90);
  // Upper half of the ball blue, lower half white-grey, corners background.
  const Rgba8 top = image.at(60, 30), bottom = image.at(60, 60), corner = image.at(0, 0);
  EXPECT_GT(top.b, 100);
  EXPECT_LT(top.r, 30);
  EXPECT_GT(bottom.r, 60);
  EXPECT_NEAR(bottom.r, bottom.b, 6);
  EXPECT_EQ(corner, (Rgba8{40, 44, 52, 255}));
}

TEST(RenderCommand, TurntableWritesNumberedFrames) {
  test::TempDir dir;
  write_mesh(test::icosphere(1), dir / "ball.ply");
  ASSERT_EQ(run("render " + (dir / "ball.ply").string() + " -o " + (dir / "t.png").string() +
                " --width 32 --height 32 --turntable 3"),
            0);
  for (const char* name : {"t_000.png", "t_001.png", "t_002.png"}) EXPECT_TRUE(std::filesystem::exists(dir / name));
  EXPECT_FALSE(std::filesystem::exists(dir / "t_003.png"));
}

TEST(RenderCommand, BadInputExitsNonZeroWithoutOutput) {
  test::TempDir dir;
  EXPECT_NE(run("render " + (dir / "missing.ply").string() + " -o " + (dir / "x.png").string()), 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
  write_mesh(test::icosphere(1), dir / "ball.ply");
  EXPECT_NE(run("render " + (dir / "ball.ply").string() + " -o " + (dir / "x.jpg").string()), 0);
  EXPECT_NE(run("render " + (dir / "ball.ply").string() + " -o " + (dir / "x.png").string() + " --width 0"), 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

}  // namespace
}  // namespace scanpaint::render
#endif
