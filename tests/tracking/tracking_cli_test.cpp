// `scanpaint emulate fastrak` and `scanpaint calibrate-tip`, run as a user would: the emulator as a separate
// process on a pseudo-terminal, the driver in this one.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "emulator_rig.h"
#include "io/mesh_io.h"
#include "support/run.h"
#include "tracking/pose_log.h"
#include "tracking/replay_source.h"

extern char** environ;

namespace scanpaint::tracking {
namespace {

using ::testing::HasSubstr;

// A child process stopped (SIGTERM, then SIGKILL) and reaped when the test is done with it.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv) {
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], nullptr, nullptr, args.data(), environ) != 0) pid_ = -1;
  }
  ~Child() { stop(); }
  bool started() const { return pid_ > 0; }
  //! Waits up to `timeout` for the child to exit by itself; its exit status (128 + signal when a signal
  //! ended it), or nullopt when it is still running.
  std::optional<int> wait_for_exit(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return status_;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    do {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return status_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    } while (std::chrono::steady_clock::now() < deadline);
    return std::nullopt;
  }
  //! Exit status after SIGTERM (or the natural exit); 128 + signal when killed.
  int stop() {
    if (pid_ <= 0) return status_;
    ::kill(pid_, SIGTERM);
    if (const std::optional<int> status = wait_for_exit(std::chrono::seconds(10))) return *status;
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    status_ = 128 + SIGKILL;
    return status_;
  }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
};

TEST(TrackingCli, EmulateThenRecordThenCalibrateTip) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(2), dir / "ball.ply");
  const auto link = dir / "fastrak";
  Child emulator({scanpaint::test::cli_path(),
                  "emulate",
                  "fastrak",
                  "--object",
                  (dir / "ball.ply").string(),
                  "--link",
                  link.string(),
                  "--seed",
                  "4",
                  "--truth",
                  (dir / "truth.json").string(),
                  "--mesh-units",
                  "in",
                  "--pivot",
                  "3",
                  "--tip-offset",
                  "4.5,0.3,-0.25",
                  "--rate",
                  "240",
                  "--baud",
                  "0"});
  ASSERT_TRUE(emulator.started());
  ASSERT_TRUE(test_rig::eventually([&] { return std::filesystem::exists(link); }));

  // The hidden truth: a similarity taking tracker inches to mesh inches (scale 1, the mesh is in inches).
  std::ifstream truth_file(dir / "truth.json");
  const auto truth = nlohmann::json::parse(truth_file);
  ASSERT_TRUE(truth.contains("mesh_from_tracker"));
  EXPECT_EQ(truth["method"], "virtual-fastrak-truth");

  FastrakConfig config;
  config.port = link;
  config.command_pause = std::chrono::milliseconds(0);
  config.tip_offset = Eigen::Vector3d::Zero();
  FastrakSource driver(config);
  PoseLogRecorder recorder(dir / "poses.csv");
  driver.start();
  RecordingLimits limits;
  limits.max_samples = 600;  // 2.5 s of the 3 s pivot at 240 Hz
  limits.max_duration = std::chrono::seconds(40);
  EXPECT_EQ(record_source(driver, recorder, limits), 600u);
  driver.stop();
  recorder.commit();
  EXPECT_EQ(emulator.stop(), 0);
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link))) << "the link outlived the emulator";

  const auto r =
      scanpaint::test::run({scanpaint::test::cli_path(), "calibrate-tip", "--poses", (dir / "poses.csv").string(), "--pressed-only"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const Eigen::Vector3d offset(j["tip_offset"][0], j["tip_offset"][1], j["tip_offset"][2]);
  EXPECT_LT((offset - Eigen::Vector3d(4.5, 0.3, -0.25)).norm(), 0.5 / 25.4) << r.out;
  EXPECT_EQ(j["units"], "in");
  EXPECT_GT(j["used"].get<int>(), 500);
  EXPECT_LT(j["rms_mm"].get<double>(), 3.0);

  const auto with_current = scanpaint::test::run(
      {scanpaint::test::cli_path(), "calibrate-tip", "--poses", (dir / "poses.csv").string(), "--current-offset", "1,0,0"});
  ASSERT_EQ(with_current.exit_code, 0) << with_current.err;
  EXPECT_NEAR(nlohmann::json::parse(with_current.out)["tip_offset"][0].get<double>(), 5.5, 0.02);
}

TEST(TrackingCli, RecordWritesWhatTheSourceDeliveredEveryColumnIncluded) {
  scanpaint::test::TempDir dir;
  std::vector<PoseSample> samples(120);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].t_s = 0.004 * static_cast<double>(i);
    samples[i].position = {0.5 * static_cast<double>(i), -1.25, 3.0 + 1e-7 * static_cast<double>(i)};
    samples[i].orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * static_cast<double>(i), Eigen::Vector3d::UnitY()));
    samples[i].station = 1 + static_cast<int>(i % 2);
    samples[i].pressed = i % 10 > 4;
    samples[i].force = samples[i].pressed ? static_cast<float>(i) / 128.0f : 0.0f;
  }
  write_pose_log(samples, dir / "in.csv");
  const auto r = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source",
                                       "replay:" + (dir / "in.csv").string() + "?speed=0", "-o",
                                       (dir / "out.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("record: 120 samples from replay"));
  const auto back = read_pose_log(dir / "out.csv");
  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(back[i].position, samples[i].position) << i;
    EXPECT_NEAR(back[i].orientation.angularDistance(samples[i].orientation), 0.0, 1e-12) << i;
    EXPECT_EQ(back[i].station, samples[i].station) << i;
    EXPECT_EQ(back[i].pressed, samples[i].pressed) << i;
    EXPECT_EQ(back[i].force, samples[i].force) << i;
  }
  // --samples stops early.
  const auto some = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source",
                                          "replay:" + (dir / "in.csv").string() + "?speed=0", "-o",
                                          (dir / "some.csv").string(), "--samples", "25"});
  ASSERT_EQ(some.exit_code, 0) << some.err;
  EXPECT_EQ(read_pose_log(dir / "some.csv").size(), 25u);
}

TEST(TrackingCli, RecordRefusesBadSourcesAndWritesNothingWithoutSamples) {
  scanpaint::test::TempDir dir;
  const auto unknown = scanpaint::test::run(
      {scanpaint::test::cli_path(), "record", "--source", "polaris:/dev/x", "-o", (dir / "a.csv").string()});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_THAT(unknown.err, HasSubstr("unknown source kind 'polaris' (known: fastrak, opentrack, replay"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.csv"));
  const auto bad_key = scanpaint::test::run(
      {scanpaint::test::cli_path(), "record", "--source", "opentrack:0?rate=5", "-o", (dir / "a.csv").string()});
  EXPECT_EQ(bad_key.exit_code, 1);
  EXPECT_THAT(bad_key.err, HasSubstr("unknown key 'rate' for opentrack"));
  {
    std::ofstream empty(dir / "empty.csv");
    empty << "t,x,y,z,qw,qx,qy,qz,pressed\n";
  }
  const auto none = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source",
                                          "replay:" + (dir / "empty.csv").string(), "-o", (dir / "a.csv").string()});
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_THAT(none.err, HasSubstr("no samples from replay"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.csv"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1) << "a temporary file was left";
  // A silent UDP port for a short while: nothing received, nothing written.
  const auto silent = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source", "opentrack:127.0.0.1:0",
                                            "-o", (dir / "a.csv").string(), "--duration", "0.3"});
  EXPECT_EQ(silent.exit_code, 1);
  EXPECT_THAT(silent.err, HasSubstr("no samples from opentrack udp 127.0.0.1:"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.csv"));
}

TEST(TrackingCli, RecordTheVirtualFastrakWithItsObjectSensor) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(2), dir / "ball.ply");
  const auto link = dir / "fastrak";
  Child emulator({scanpaint::test::cli_path(), "emulate", "fastrak", "--object", (dir / "ball.ply").string(), "--link",
                  link.string(), "--reference-sensor", "--rate", "240", "--baud", "0", "--duration", "60"});
  ASSERT_TRUE(emulator.started());
  ASSERT_TRUE(test_rig::eventually([&] { return std::filesystem::exists(link); }));
  const auto r = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source",
                                       "fastrak:" + link.string() + "?stations=1,2", "-o", (dir / "poses.csv").string(),
                                       "--samples", "200", "--duration", "40"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(emulator.stop(), 0);
  const auto samples = read_pose_log(dir / "poses.csv");
  ASSERT_EQ(samples.size(), 200u);
  EXPECT_EQ(samples[0].status & pose_status::kForce, 0u) << "the Fastrak has no force sensor: no force column";
  std::size_t second = 0;
  for (const auto& s : samples) second += s.station == 2 ? 1 : 0;
  // The device sends both stations each cycle.
  EXPECT_GT(second, 80u);
  EXPECT_LT(second, 120u);
}

// VRPN from outside: `emulate vrpn` serves the virtual world's strokes and object sensor on a port the system
// picks, `record --source vrpn:...` connects straight to it (tcp://) and writes both stations and the button.
TEST(TrackingCli, RecordTheEmulatedVrpnServer) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(2), dir / "ball.ply");
  {
    std::ofstream strokes(dir / "strokes.csv");
    strokes << "stroke,x,y,z\n1,0,0,1\n1,0.3,0,0.95\n";
  }
  Child emulator({scanpaint::test::cli_path(), "emulate", "vrpn", "--object", (dir / "ball.ply").string(), "--strokes",
                  (dir / "strokes.csv").string(), "--object-sensor", "1", "--address", "127.0.0.1", "--port", "0",
                  "--port-file", (dir / "port").string(), "--mesh-units", "in", "--duration", "60"});
  ASSERT_TRUE(emulator.started());
  ASSERT_TRUE(test_rig::eventually([&] { return std::filesystem::exists(dir / "port") && std::filesystem::file_size(dir / "port") > 0; }));
  std::string port;
  std::ifstream(dir / "port") >> port;
  const auto r = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source",
                                       "vrpn:Tracker0@tcp://127.0.0.1:" + port + "?stylus=0&object=1&button=Button0",
                                       "-o", (dir / "poses.csv").string(), "--samples", "400", "--duration", "40"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(emulator.stop(), 0);
  const auto samples = read_pose_log(dir / "poses.csv");
  ASSERT_EQ(samples.size(), 400u);
  std::size_t object = 0, pressed = 0;
  for (const auto& s : samples) {
    object += s.station == 2 ? 1 : 0;
    pressed += s.station == 1 && s.pressed ? 1 : 0;
    EXPECT_LT(s.position.norm(), 10.0) << "metres, near the origin of the emulated room";
  }
  EXPECT_GT(object, 100u);
  EXPECT_GT(pressed, 0u) << "the stroke's button reached the log";
}

#ifdef SCANPAINT_HAVE_OPENXR
// The whole OpenXR path from outside: `emulate openxr-runtime` writes the test runtime's manifest and motion,
// `record --source openxr?...` reads it through the Khronos loader (XR_RUNTIME_JSON) into POSES.csv.
TEST(TrackingCli, RecordTheMxInkThroughTheEmulatedOpenXrRuntime) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(2), dir / "ball.ply");
  {
    std::ofstream strokes(dir / "strokes.csv");
    strokes << "stroke,x,y,z\n1,0,0,1\n1,0.3,0,0.95\n";
  }
  const auto emulated = scanpaint::test::run({scanpaint::test::cli_path(), "emulate", "openxr-runtime", "--object",
                                              (dir / "ball.ply").string(), "--out", (dir / "xr").string(), "--stylus",
                                              "mx-ink", "--strokes", (dir / "strokes.csv").string(), "--object-role",
                                              "waist", "--mesh-units", "in"});
  ASSERT_EQ(emulated.exit_code, 0) << emulated.err;
  ASSERT_TRUE(std::filesystem::exists(dir / "xr" / "runtime.json"));
  // The child inherits this process's environment: the manifest, and LeakSanitizer told about the loader's
  // own per-instance leak (see openxr_test.cpp).
  {
    std::ofstream suppressions(dir / "lsan.supp");
    suppressions << "leak:libopenxr_loader.so\n";
  }
  ::setenv("XR_RUNTIME_JSON", (dir / "xr" / "runtime.json").c_str(), 1);
  const char* old_lsan = std::getenv("LSAN_OPTIONS");
  const std::string saved_lsan = old_lsan ? old_lsan : "";
  ::setenv("LSAN_OPTIONS", ("suppressions=" + (dir / "lsan.supp").string()).c_str(), 1);
  const auto r = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source",
                                       "openxr?stylus=mx-ink&object=waist", "-o", (dir / "poses.csv").string(),
                                       "--samples", "300", "--duration", "30"});
  ::unsetenv("XR_RUNTIME_JSON");
  if (old_lsan) {
    ::setenv("LSAN_OPTIONS", saved_lsan.c_str(), 1);
  } else {
    ::unsetenv("LSAN_OPTIONS");
  }
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("units m"));
  const auto samples = read_pose_log(dir / "poses.csv");
  ASSERT_EQ(samples.size(), 300u);
  std::size_t stylus = 0, object = 0, pressed_with_force = 0, pressed = 0;
  for (const auto& s : samples) {
    (s.station == 2 ? object : stylus) += 1;
    EXPECT_NE(s.status & pose_status::kForce, 0u) << "the MX Ink's tip force is a reading";
    if (s.station == 1 && s.pressed) {
      ++pressed;
      pressed_with_force += s.force > 0.0f ? 1 : 0;
    }
  }
  EXPECT_GT(stylus, 100u);
  EXPECT_GT(object, 100u);
  EXPECT_GT(pressed, 0u) << "the stroke was pressed";
  EXPECT_EQ(pressed_with_force, pressed) << "a pressed MX Ink tip has force";
  // Bad OpenXR options are refused by name before any runtime is touched.
  const auto bad = scanpaint::test::run({scanpaint::test::cli_path(), "record", "--source", "openxr?stylus=wand", "-o",
                                         (dir / "x.csv").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("stylus 'wand' not accepted (controller, vive-tracker, mx-ink)"));
}
#endif

TEST(TrackingCli, CalibrateTipErrorsNameTheFileAndLine) {
  scanpaint::test::TempDir dir;
  const auto missing = scanpaint::test::run({scanpaint::test::cli_path(), "calibrate-tip", "--poses", (dir / "none.csv").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("none.csv"));
  {
    std::ofstream bad(dir / "bad.csv");
    bad << "t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,1,0,0,0,0\n0.1,1,2,3,2,0,0,0,0\n";
  }
  const auto malformed = scanpaint::test::run({scanpaint::test::cli_path(), "calibrate-tip", "--poses", (dir / "bad.csv").string()});
  EXPECT_EQ(malformed.exit_code, 1);
  EXPECT_THAT(malformed.err, HasSubstr("bad.csv: line 3: quaternion"));
  {
    std::ofstream still(dir / "still.csv");
    still << "t,x,y,z,qw,qx,qy,qz,pressed\n";
    for (int i = 0; i < 20; ++i) still << i * 0.01 << ",1,2,3,1,0,0,0,1\n";
  }
  const auto degenerate = scanpaint::test::run({scanpaint::test::cli_path(), "calibrate-tip", "--poses", (dir / "still.csv").string()});
  EXPECT_EQ(degenerate.exit_code, 1);
  EXPECT_THAT(degenerate.err, HasSubstr("swing"));
}

TEST(TrackingCli, EmulateRejectsBadArgumentsWithoutLeavingALink) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(1), dir / "ball.ply");
  const auto link = dir / "fastrak";
  const auto bad_fault = scanpaint::test::run({scanpaint::test::cli_path(), "emulate", "fastrak", "--object", (dir / "ball.ply").string(),
                                    "--link", link.string(), "--faults", "sparks=1"});
  EXPECT_EQ(bad_fault.exit_code, 1);
  EXPECT_THAT(bad_fault.err, HasSubstr("sparks"));
  const auto bad_vertex = scanpaint::test::run({scanpaint::test::cli_path(), "emulate", "fastrak", "--object", (dir / "ball.ply").string(),
                                     "--link", link.string(), "--pairs", "1,2,9999"});
  EXPECT_EQ(bad_vertex.exit_code, 1);
  EXPECT_THAT(bad_vertex.err, HasSubstr("9999"));
  { std::ofstream occupied(dir / "occupied"); }
  const auto in_the_way = scanpaint::test::run({scanpaint::test::cli_path(), "emulate", "fastrak", "--object", (dir / "ball.ply").string(),
                                     "--link", (dir / "occupied").string(), "--duration", "1"});
  EXPECT_EQ(in_the_way.exit_code, 1);
  EXPECT_THAT(in_the_way.err, HasSubstr("not a symbolic link"));
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link)));
}

// --duration 0 or -1 used to run forever, --pivot -3 and a seed beyond 64 bits were taken, and --rate 0
// failed later with a message that did not name the option.
TEST(TrackingCli, EmulateRefusesOutOfRangeOptionsByName) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(1), dir / "ball.ply");
  const auto link = dir / "fastrak";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--rate", "0"},      {"--rate", "nan"},    {"--duration", "0"},
      {"--duration", "-1"}, {"--pivot", "-3"},    {"--seed", "18446744073709551616"},
      {"--seed", "-1"},     {"--noise-in", "-1"}, {"--lift-fraction", "2"}};
  for (const auto& [option, value] : cases) {
    const auto r = scanpaint::test::run({scanpaint::test::cli_path(), "emulate", "fastrak", "--object", (dir / "ball.ply").string(),
                              "--link", link.string(), option, value});
    EXPECT_EQ(r.exit_code, 1) << option << " " << value << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr(option)) << value;
    EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link))) << option << " " << value;
  }
}

TEST(TrackingCli, EmulateUnknownDeviceListsTheKnownOnes) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(1), dir / "ball.ply");
  const auto unknown = scanpaint::test::run({scanpaint::test::cli_path(), "emulate", "polaris", "--object", (dir / "ball.ply").string(),
                                  "--link", (dir / "link").string()});
  EXPECT_EQ(unknown.exit_code, 1) << unknown.err;
  EXPECT_THAT(unknown.err, HasSubstr("polaris"));
  EXPECT_THAT(unknown.err, HasSubstr("fastrak"));
  const auto none = scanpaint::test::run({scanpaint::test::cli_path(), "emulate"});
  EXPECT_EQ(none.exit_code, 1) << none.err;
  EXPECT_THAT(none.err, HasSubstr("fastrak"));
}

TEST(TrackingCli, EmulateExitsWhenTheScriptIsDone) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(1), dir / "ball.ply");
  {
    std::ofstream strokes(dir / "strokes.csv");
    strokes << "stroke,x,y,z\n1,0,0,1\n1,0.2,0,0.98\n2,1,0,0\n2,0.98,0.2,0\n";
  }
  const auto link = dir / "fastrak";
  Child emulator({scanpaint::test::cli_path(), "emulate", "fastrak", "--object", (dir / "ball.ply").string(), "--link",
                  link.string(), "--strokes", (dir / "strokes.csv").string(), "--mesh-units", "in", "--rate", "240",
                  "--baud", "0", "--exit-when-done", "--duration", "60"});
  ASSERT_TRUE(emulator.started());
  ASSERT_TRUE(test_rig::eventually([&] { return std::filesystem::exists(link); }));
  FastrakConfig config;
  config.port = link;
  config.command_pause = std::chrono::milliseconds(0);
  config.reconnect_initial = std::chrono::milliseconds(50);
  FastrakSource driver(config);
  driver.start();
  auto samples = test_rig::collect(driver, [&](const std::vector<PoseSample>&) {
    return driver.status() == SourceStatus::disconnected && driver.counters().samples > 0;
  });
  driver.stop();
  std::size_t pressed = 0;
  for (const auto& s : samples) pressed += s.pressed ? 1 : 0;
  // Two strokes of 0.2 in at 3 in/s, about 16 samples each at 240 Hz, with the tip lifted before and after.
  EXPECT_GT(pressed, 20u);
  EXPECT_LT(pressed, samples.size());
  // It exits by itself once the script is played (no SIGTERM needed), with status 0.
  EXPECT_EQ(emulator.wait_for_exit(std::chrono::seconds(30)), std::optional<int>(0));
}

}  // namespace
}  // namespace scanpaint::tracking
