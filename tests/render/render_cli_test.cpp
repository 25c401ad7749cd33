// `scanpaint render` end to end: a mesh file in, PNG files out, checked at known pixels.
#include <gtest/gtest.h>

#include <gmock/gmock.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include "io/mesh_io.h"
#include "render/image.h"
#include "support/run.h"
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
  io::write_mesh(mesh, dir / "ball.ply");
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
  io::write_mesh(test::icosphere(1), dir / "ball.ply");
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
  io::write_mesh(test::icosphere(1), dir / "ball.ply");
  EXPECT_NE(run("render " + (dir / "ball.ply").string() + " -o " + (dir / "x.jpg").string()), 0);
  EXPECT_NE(run("render " + (dir / "ball.ply").string() + " -o " + (dir / "x.png").string() + " --width 0"), 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}


// The extent of the pixels that are not background.
struct Extent {
  int width = 0, height = 0;
};
Extent drawn_extent(const RgbaImage& image) {
  int x0 = image.width, y0 = image.height, x1 = -1, y1 = -1;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (!(image.at(x, y) == Rgba8{40, 44, 52, 255})) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  return x1 < 0 ? Extent{} : Extent{x1 - x0 + 1, y1 - y0 + 1};
}

// A Z-up scan (a post five times as tall along Z as it is wide) was drawn lying down: render assumed +Y.
TEST(RenderCommand, UpAxisStandsAZUpMeshUpright) {
  test::TempDir dir;
  Mesh post = test::icosphere(2);
  for (Vec3f& p : post.positions) p = Vec3f(0.2f * p.x(), 0.2f * p.y(), p.z());
  io::write_mesh(post, dir / "post.ply");
  const auto render_with = [&](const std::vector<std::string>& extra, const std::string& name) {
    std::vector<std::string> argv = {test::cli_path(),  "render",    (dir / "post.ply").string(), "-o",
                                     (dir / name).string(), "--width", "120", "--height", "120",
                                     "--azimuth",       "90",        "--elevation",          "0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    const auto r = test::run(argv);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? drawn_extent(read_image(dir / name)) : Extent{};
  };
  const Extent lying = render_with({}, "y.png");
  EXPECT_GT(lying.width, 2 * lying.height) << lying.width << "x" << lying.height;
  const Extent upright = render_with({"--up", "z"}, "z.png");
  EXPECT_GT(upright.height, 2 * upright.width) << upright.width << "x" << upright.height;
  const Extent upside_down = render_with({"--up=-z"}, "minus_z.png");
  EXPECT_GT(upside_down.height, 2 * upside_down.width) << upside_down.width << "x" << upside_down.height;

  const auto bad = test::run({test::cli_path(), "render", (dir / "post.ply").string(), "-o",
                              (dir / "w.png").string(), "--up", "w"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, ::testing::HasSubstr("--up"));
  EXPECT_FALSE(std::filesystem::exists(dir / "w.png"));
}

// CLI::Range and CLI::PositiveNumber let NaN through, and a float takes 1e300 as infinity: each used to
// write a blank PNG with exit 0.
TEST(RenderCommand, NonFiniteViewParametersAreRefusedByName) {
  test::TempDir dir;
  io::write_mesh(test::icosphere(1), dir / "ball.ply");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--azimuth", "nan"}, {"--azimuth", "inf"},   {"--azimuth", "1e300"}, {"--elevation", "nan"},
      {"--elevation", "-inf"}, {"--scale", "nan"}, {"--scale", "inf"}};
  for (const auto& [option, value] : cases) {
    const auto r = test::run({test::cli_path(), "render", (dir / "ball.ply").string(), "-o",
                              (dir / "x.png").string(), "--width", "16", "--height", "16", option, value});
    EXPECT_EQ(r.exit_code, 1) << option << " " << value << ": " << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr(option)) << value;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.png")) << option << " " << value;
  }
}

}  // namespace
}  // namespace scanpaint::render
#endif
