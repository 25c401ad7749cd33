// The painter's projector window under Xvfb (one monitor: a window, not fullscreen): `scanpaint paint
// --projector` paints a mouse stroke, and the projector's last image equals the projector's image of the
// exported painted mesh drawn here headless through the same GPU pass. Suite PainterWindow, so that it takes
// the X display lock with the other window tests; skipped, with the reason, when no X server can be started.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "io/mesh_io.h"
#include "projector/projector_colors.h"
#include "projector/projector_file.h"
#include "render/headless_context.h"
#include "render/image.h"
#include "render/projector_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "support/virtual_display.h"

#ifdef SCANPAINT_CLI_PATH
namespace scanpaint::app {
namespace {

//! 320 × 180, looking down -Z at the origin from z = 4 (tracker = mesh frame), with lens distortion.
projector::ProjectorRecord window_test_projector() {
  projector::ProjectorRecord record;
  projector::ProjectorModel& m = record.model;
  m.width = 320;
  m.height = 180;
  m.fx = m.fy = 300;
  m.cx = 160.3;
  m.cy = 89.6;
  m.distortion = {-0.1, 0.02, 0.001, 0, 0};
  m.projector_from_tracker = Eigen::Isometry3d::Identity();
  m.projector_from_tracker.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  m.projector_from_tracker.translation() = Eigen::Vector3d(0, 0, 4);
  record.touches = record.inliers = 0;
  return record;
}

TEST(PainterWindow, ProjectorWindowShowsThePaintAsTheHeadlessPassDoes) {
  if (!test::have_xvfb()) GTEST_SKIP() << "Xvfb is not installed (package xvfb)";
  test::TempDir dir;
  Mesh ball = test::icosphere(4);
  ball.colors.assign(ball.vertex_count(), kDefaultColor);
  io::write_mesh(ball, dir / "ball.ply");
  projector::write_projector(window_test_projector(), dir / "projector.json");
  std::ofstream(dir / "script.txt") << "registration identity\nwait 2\ndrag 300 300 500 300 20\nwait 3\nsave "
                                    << (dir / "painted.ply").string() << "\nquit\n";
  const test::VirtualDisplay display(dir / "xvfb.txt");
  if (!display.ok()) GTEST_SKIP() << "no X server could be started: " << display.error();
  const std::string command = display.env() + std::string(SCANPAINT_CLI_PATH) + " paint " + (dir / "ball.ply").string() +
                              " --width 800 --height 600 --no-ui --no-vsync --projector " +
                              (dir / "projector.json").string() + " --projector-screenshot " +
                              (dir / "projected.png").string() + " --play " + (dir / "script.txt").string() + " >" +
                              (dir / "log.txt").string() + " 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream log_file(dir / "log.txt");
  const std::string log((std::istreambuf_iterator<char>(log_file)), std::istreambuf_iterator<char>());
  ASSERT_EQ(status, 0) << log;
  const render::RgbaImage shown = render::read_image(dir / "projected.png");
  ASSERT_EQ(shown.width, 320);
  ASSERT_EQ(shown.height, 180);

  // The same image from the exported mesh, paint only (the ball's own colour is white), drawn headless.
  std::unique_ptr<render::HeadlessContext> context;
  try {
    context = std::make_unique<render::HeadlessContext>();
  } catch (const std::exception& e) {
    GTEST_SKIP() << "no headless OpenGL context to compare with: " << e.what();
  }
  Mesh painted = io::read_mesh(dir / "painted.ply");
  const std::vector<Rgba8> own(painted.vertex_count(), kDefaultColor);
  std::vector<Rgba8> cast(painted.vertex_count());
  projector::projector_colors(painted.colors, own, {}, cast);
  painted.colors = cast;
  render::GlProjectorRenderer renderer(window_test_projector().model);
  renderer.upload_mesh(painted);
  renderer.draw_object(Similarity{});
  const render::RgbaImage expected = renderer.read_pixels();
  std::size_t same = 0, lit = 0;
  for (std::size_t i = 0; i < shown.pixels.size(); ++i) {
    const Rgba8 a = shown.pixels[i], b = expected.pixels[i];
    same += std::abs(a.r - b.r) <= 2 && std::abs(a.g - b.g) <= 2 && std::abs(a.b - b.b) <= 2;
    lit += b.r + b.g + b.b > 0;
  }
  EXPECT_GT(lit, 30u) << "the stroke's paint reaches the projector's image";
  EXPECT_LT(lit, shown.pixels.size() / 4) << "paint only: the unpainted ball is black";
  EXPECT_GE(same, shown.pixels.size() - shown.pixels.size() / 500) << log;
}

}  // namespace
}  // namespace scanpaint::app
#endif
