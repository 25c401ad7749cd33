// The painter in a real window under Xvfb with Mesa's software OpenGL: open the bunny, paint a stroke with
// the mouse and one with the tracker (scripted events through the window's own handlers, scripted stylus
// samples through its tracker path), take screenshots with glReadPixels, and check that paint appears along
// each stroke and nowhere else. Skipped, with the reason, when no X server
// can be started.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "render/image.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "support/virtual_display.h"

#ifdef SCANPAINT_CLI_PATH
namespace scanpaint::app {
namespace {

using test::have_xvfb;
using test::VirtualDisplay;

float distance_to_segment(float x, float y, float x0, float y0, float x1, float y1) {
  const float dx = x1 - x0, dy = y1 - y0;
  const float t = std::clamp(((x - x0) * dx + (y - y0) * dy) / (dx * dx + dy * dy), 0.0f, 1.0f);
  return std::hypot(x - (x0 + t * dx), y - (y0 + t * dy));
}

bool reddish(Rgba8 c) { return c.r > 90 && c.r > 2 * c.g && c.r > 2 * c.b; }

struct PainterRun {
  int status = 0;
  std::string log;
  bool skipped = false;  //!< no X server could be started (log says why)
};

// Runs `scanpaint paint` on a copy of the bunny in `dir` (so that its project goes there) under Xvfb, playing
// `script` in an 800 x 600 window with no panels.
PainterRun run_painter(const test::TempDir& dir, const std::string& script) {
  std::ofstream(dir / "script.txt") << script;
  std::filesystem::copy_file(test::glmark2_bunny_path(), dir / "bunny.obj");
  PainterRun run;
  const VirtualDisplay display(dir / "xvfb.txt");
  if (!display.ok()) {
    run.skipped = true;
    run.log = display.error();
    return run;
  }
  const std::string command = display.env() + std::string(SCANPAINT_CLI_PATH) + " paint " +
                              (dir / "bunny.obj").string() + " --width 800 --height 600 --no-ui --no-vsync --play " +
                              (dir / "script.txt").string() + " >" + (dir / "log.txt").string() + " 2>&1";
  run.status = std::system(command.c_str());
  std::ifstream log_file(dir / "log.txt");
  run.log.assign(std::istreambuf_iterator<char>(log_file), std::istreambuf_iterator<char>());
  return run;
}

// before.png and after.png in `dir` differ only within 30 px of the stroke segment (the brush reaches about
// 11 px here), in more than `min_changed` pixels, and every pixel along the segment that showed the mesh
// before now shows red paint.
void expect_stroke_only(const test::TempDir& dir, float x0, float y0, float x1, float y1, int min_changed) {
  const render::RgbaImage before = render::read_image(dir / "before.png");
  const render::RgbaImage after = render::read_image(dir / "after.png");
  ASSERT_EQ(before.width, 800);
  ASSERT_EQ(before.height, 600);
  ASSERT_EQ(after.width, 800);
  ASSERT_EQ(after.height, 600);
  int changed_far = 0, changed_near = 0;
  for (int y = 0; y < 600; ++y)
    for (int x = 0; x < 800; ++x) {
      if (before.at(x, y) == after.at(x, y)) continue;
      const float d = distance_to_segment(static_cast<float>(x), static_cast<float>(y), x0, y0, x1, y1);
      (d > 30 ? changed_far : changed_near) += 1;
    }
  EXPECT_EQ(changed_far, 0);
  EXPECT_GT(changed_near, min_changed);
  const Rgba8 background = before.at(5, 5);
  int on_mesh = 0, painted = 0;
  for (int i = 0; i <= 40; ++i) {
    const float s = static_cast<float>(i) / 40;
    const int x = static_cast<int>(std::lround(x0 + s * (x1 - x0)));
    const int y = static_cast<int>(std::lround(y0 + s * (y1 - y0)));
    if (before.at(x, y) == background) continue;
    ++on_mesh;
    const bool red = reddish(after.at(x, y));
    painted += red;
    EXPECT_TRUE(red) << "(" << x << ", " << y << ")";
  }
  EXPECT_GT(on_mesh, 30);
  EXPECT_EQ(painted, on_mesh);
}

TEST(PainterWindow, MouseStrokePaintsWhereItWentAndNowhereElse) {
  if (!have_xvfb()) GTEST_SKIP() << "Xvfb is not installed (package xvfb)";
  test::TempDir dir;
  // The bunny's body spans the middle of an 800 x 600 view at the default framing.
  const float x0 = 330, y0 = 330, x1 = 470, y1 = 350;
  std::ostringstream script;
  script << "wait 3\nscreenshot " << (dir / "before.png").string() << "\n"
         << "drag " << x0 << " " << y0 << " " << x1 << " " << y1 << " 25\n"
         << "move 780 20\n"  // the brush outline leaves the mesh
         << "wait 2\nscreenshot " << (dir / "after.png").string() << "\n"
         << "save " << (dir / "painted.ply").string() << "\nquit\n";
  const PainterRun run = run_painter(dir, script.str());
  if (run.skipped) GTEST_SKIP() << "no X server could be started: " << run.log;
  ASSERT_EQ(run.status, 0) << run.log;
  expect_stroke_only(dir, x0, y0, x1, y1, 500);
  // The exported mesh carries the paint; the project and its journal were made beside the mesh.
  EXPECT_TRUE(std::filesystem::exists(dir / "painted.ply"));
  EXPECT_TRUE(std::filesystem::exists(dir / "bunny.scanpaint"));
  EXPECT_TRUE(std::filesystem::exists(dir / "bunny.scanpaint.journal"));
}

// The same with the tracker: scripted stylus samples (the surface point under each pixel, mapped into the
// tracker frame by the registration) go through the painter's tracker path, not the mouse's. The stroke
// is over the haunch, away from the mouse test's.
TEST(PainterWindow, TrackerStrokePaintsWhereItWentAndNowhereElse) {
  if (!have_xvfb()) GTEST_SKIP() << "Xvfb is not installed (package xvfb)";
  test::TempDir dir;
  const float x0 = 390, y0 = 390, x1 = 520, y1 = 410;
  std::ostringstream script;
  script << "wait 3\nscreenshot " << (dir / "before.png").string() << "\n"
         << "registration identity\n"
         << "tracker_drag " << x0 << " " << y0 << " " << x1 << " " << y1 << " 25\n"
         << "wait 2\nscreenshot " << (dir / "after.png").string() << "\nquit\n";
  const PainterRun run = run_painter(dir, script.str());
  if (run.skipped) GTEST_SKIP() << "no X server could be started: " << run.log;
  ASSERT_EQ(run.status, 0) << run.log;
  expect_stroke_only(dir, x0, y0, x1, y1, 300);
}

// The demo in a window: the virtual Fastrak's strokes (a tracker, not the mouse) paint the bunny on screen.
TEST(PainterWindow, DemoPaintsWithTheVirtualTrackerInTheWindow) {
  if (!have_xvfb()) GTEST_SKIP() << "Xvfb is not installed (package xvfb)";
  test::TempDir dir;
  const VirtualDisplay display(dir / "xvfb.txt");
  if (!display.ok()) GTEST_SKIP() << "no X server could be started: " << display.error();
  const std::string command = display.env() + std::string(SCANPAINT_CLI_PATH) +
                              " demo --quick --exit-when-done -o " + (dir / "out").string() + " --screenshot " +
                              (dir / "demo.png").string() + " >" + (dir / "log.txt").string() + " 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream log_file(dir / "log.txt");
  const std::string log((std::istreambuf_iterator<char>(log_file)), std::istreambuf_iterator<char>());
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("registered"), std::string::npos) << log;
  EXPECT_EQ(log.find("running the demo headless"), std::string::npos) << "the window did not open:\n" << log;
  const render::RgbaImage image = render::read_image(dir / "demo.png");
  // The last view (from +x, after the mouse stroke) shows the tracker's red and blue strokes on the side.
  int red = 0, blue = 0;
  for (const Rgba8& p : image.pixels) {
    red += p.r > 120 && p.g < 70 && p.b < 70;
    blue += p.b > 120 && p.r < 80 && p.g < 110;
  }
  EXPECT_GT(red, 50) << log;
  EXPECT_GT(blue, 50) << log;
}

TEST(PainterWindow, NoDisplayIsAClearError) {
  test::TempDir dir;
  const std::string command = "env -u DISPLAY -u WAYLAND_DISPLAY " + std::string(SCANPAINT_CLI_PATH) + " paint " +
                              test::glmark2_bunny_path().string() + " >" + (dir / "log.txt").string() + " 2>&1";
  EXPECT_NE(std::system(command.c_str()), 0);
  std::ifstream log_file(dir / "log.txt");
  const std::string log((std::istreambuf_iterator<char>(log_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("no display"), std::string::npos) << log;
}

}  // namespace
}  // namespace scanpaint::app
#endif
