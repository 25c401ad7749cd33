// The painter in a real window under Xvfb with Mesa's software OpenGL: open the bunny, paint a stroke with
// the mouse and one with the tracker (scripted events through the window's own handlers, scripted stylus
// samples through its tracker path), take screenshots with glReadPixels, and check that paint appears along
// each stroke and nowhere else. Skipped, with the reason, when no X server
// can be started.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "render/image.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

#ifdef SCANPAINT_CLI_PATH
namespace scanpaint::app {
namespace {

// The windowed painter runs Mesa's GLX driver, which is unloaded at exit and leaves allocations that
// LeakSanitizer cannot attribute to any module (in a sanitized build the process would exit 1 for them).
// Leak checking stays on for everything else, in-process EGL rendering included.
constexpr const char* kNoLeakCheck = "ASAN_OPTIONS=detect_leaks=0 ";

// An X server of the test's own: Xvfb started with -displayfd writes its display number once it accepts
// connections, so the client never starts too early, and it picks a free number itself. (xvfb-run, used
// before, waited for a readiness signal that a loaded machine sometimes raced past, and failed with "Failed
// to open display" three times in a row.) -noreset: by default the server resets when its last client
// disconnects, and a client connecting during the reset (the demo connects twice) fails to open the display,
// more often the more loaded the machine. Local connections need no authorization cookie.
class VirtualDisplay {
 public:
  explicit VirtualDisplay(const std::filesystem::path& log) {
    int fds[2];
    if (::pipe(fds) != 0) {
      error_ = "pipe failed";
      return;
    }
    pid_ = ::fork();
    if (pid_ == 0) {
      ::close(fds[0]);
      const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out >= 0) {
        ::dup2(out, 1);
        ::dup2(out, 2);
      }
      const std::string fd = std::to_string(fds[1]);
      ::execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "1024x768x24", "-nolisten", "tcp",
               "-noreset", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(fds[1]);
    if (pid_ < 0) {
      ::close(fds[0]);
      error_ = "fork failed";
      return;
    }
    // Wait for the number (a minute: a loaded machine starts Xvfb slowly).
    std::string text;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (text.find('\n') == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd p{fds[0], POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char buffer[32];
      const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
      if (n <= 0) break;
      text.append(buffer, static_cast<std::size_t>(n));
    }
    ::close(fds[0]);
    if (text.find('\n') == std::string::npos) {
      std::ifstream in(log);
      error_ = "Xvfb reported no display within 60 s: " +
               std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      return;
    }
    display_ = ":" + text.substr(0, text.find('\n'));
  }
  ~VirtualDisplay() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  VirtualDisplay(const VirtualDisplay&) = delete;
  VirtualDisplay& operator=(const VirtualDisplay&) = delete;

  bool ok() const { return !display_.empty(); }
  const std::string& error() const { return error_; }
  //! A shell prefix that runs a command on this display.
  std::string env() const { return "DISPLAY=" + display_ + " " + kNoLeakCheck; }

 private:
  pid_t pid_ = -1;
  std::string display_;
  std::string error_;
};

bool have_xvfb() { return std::system("command -v Xvfb >/dev/null 2>&1") == 0; }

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
