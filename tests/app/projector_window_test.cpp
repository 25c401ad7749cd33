// The painter's projector window under Xvfb (one monitor: a window, not fullscreen): `scanpaint paint
// --projector` paints a mouse stroke, and the projector's last image equals the projector's image of the
// exported painted mesh drawn here headless through the same GPU pass. Suite PainterWindow, so that it takes
// the X display lock with the other window tests; skipped, with the reason, when no X server can be started.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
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

#ifdef SCANPAINT_CLI_PATH
namespace scanpaint::app {
namespace {

// An Xvfb of the test's own that reports its display number through -displayfd once it accepts clients
// (as window_test.cpp's, named apart for the unity build).
class ProjectorTestDisplay {
 public:
  explicit ProjectorTestDisplay(const std::filesystem::path& log) {
    int fds[2];
    if (::pipe(fds) != 0) return;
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
      return;
    }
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
    if (text.find('\n') != std::string::npos) display_ = ":" + text.substr(0, text.find('\n'));
  }
  ~ProjectorTestDisplay() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  ProjectorTestDisplay(const ProjectorTestDisplay&) = delete;
  ProjectorTestDisplay& operator=(const ProjectorTestDisplay&) = delete;
  const std::string& display() const { return display_; }

 private:
  pid_t pid_ = -1;
  std::string display_;
};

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
  if (std::system("command -v Xvfb >/dev/null 2>&1") != 0) GTEST_SKIP() << "Xvfb is not installed (package xvfb)";
  test::TempDir dir;
  Mesh ball = test::icosphere(4);
  ball.colors.assign(ball.vertex_count(), kDefaultColor);
  io::write_mesh(ball, dir / "ball.ply");
  projector::write_projector(window_test_projector(), dir / "projector.json");
  std::ofstream(dir / "script.txt") << "registration identity\nwait 2\ndrag 300 300 500 300 20\nwait 3\nsave "
                                    << (dir / "painted.ply").string() << "\nquit\n";
  const ProjectorTestDisplay display(dir / "xvfb.txt");
  if (display.display().empty()) GTEST_SKIP() << "no X server could be started";
  const std::string command = "ASAN_OPTIONS=detect_leaks=0 DISPLAY=" + display.display() + " " +
                              std::string(SCANPAINT_CLI_PATH) + " paint " + (dir / "ball.ply").string() +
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
