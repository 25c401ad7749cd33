// OpenXrSource through the real Khronos loader (libopenxr_loader 1.0.20) and scanpaint's test runtime
// (src/tracking/openxr_test_runtime/), named by a manifest through XR_RUNTIME_JSON. The runtime plays a motion
// file written from the virtual world; the truth the samples are checked against is the world itself (its
// hand at the motion's frame times, in metres) and the force's closed form, not the file.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <numbers>
#include <thread>

#include "core/errors.h"
#include "emulator_rig.h"
#include "paint/canvas.h"
#include "paint/live_path.h"
#include "support/temp_dir.h"
#include "tracking/fastrak_source.h"
#include "tracking/openxr_motion.h"
#include "tracking/openxr_source.h"

// Debian 12's loader (1.0.20) leaks its per-instance record and dispatch table (about 1.5 KB) on every
// xrCreateInstance/xrDestroyInstance pair, also in a program that does nothing else; LeakSanitizer is told
// to ignore allocations made inside the loader.
extern "C" const char* __lsan_default_suppressions() { return "leak:libopenxr_loader.so\n"; }

namespace scanpaint::tracking {
namespace {

using test_rig::collect;
using test_rig::eventually;

constexpr double kMetresPerInch = 0.0254;
constexpr double kRateHz = 240;

// The force the motion presses with: 0.55 + 0.4 sin(2 pi t / 1.7), times the input's scale (see
// openxr_motion.h: trigger 1, squeeze 0.8, MX Ink tip 0.9, MX Ink middle 0.7).
double expected_force(double t_s, bool pressed, double scale) {
  return pressed ? scale * (0.55 + 0.4 * std::sin(2 * std::numbers::pi * t_s / 1.7)) : 0.0;
}

// Two short arcs on the unit sphere (a 6-inch ball: 3 in per unit), traced quickly.
HandScript two_strokes() {
  HandScript script;
  script.kind = HandScript::Kind::strokes;
  script.stroke_speed_in_s = 4;
  script.approach_s = 0.12;
  script.lift_s = 0.1;
  for (const double z : {0.3, -0.2}) {
    std::vector<Eigen::Vector3d> arc;
    const double ring = std::sqrt(1 - z * z);
    for (int i = 0; i < 12; ++i) arc.emplace_back(ring * std::cos(0.06 * i), ring * std::sin(0.06 * i), z);
    script.strokes.push_back(arc);
  }
  return script;
}

std::shared_ptr<VirtualWorld> stroke_world() {
  WorldOptions options;
  ObjectMove move;  // the object (and its tracker) turns a little while the strokes are painted
  move.start_s = 0.1;
  move.duration_s = 0.8;
  move.turn_deg = 10;
  move.shift_in = Eigen::Vector3d(0.5, 0, 0);
  options.scripted_move = move;
  return test_rig::sphere_world(two_strokes(), options);
}

// A directory with the runtime's manifest and motion; XR_RUNTIME_JSON points at it while it lives.
class RuntimeFiles {
 public:
  explicit RuntimeFiles(const OpenXrMotion& motion) {
    write_openxr_motion(motion, dir_ / "motion.txt");
    write_openxr_runtime_manifest(manifest(), SCANPAINT_OPENXR_TEST_RUNTIME_PATH, dir_ / "motion.txt");
    ::setenv("XR_RUNTIME_JSON", manifest().c_str(), 1);
  }
  ~RuntimeFiles() { ::unsetenv("XR_RUNTIME_JSON"); }
  std::filesystem::path manifest() const { return dir_ / "runtime.json"; }
  const scanpaint::test::TempDir& dir() const { return dir_; }

 private:
  scanpaint::test::TempDir dir_;
};

OpenXrConfig quick_config() {
  OpenXrConfig c;
  c.poll_rate_hz = 300;
  c.retry_interval = std::chrono::milliseconds(30);
  return c;
}

// Status changes as the callback saw them.
struct XrStatusLog {
  std::mutex mutex;
  std::vector<std::pair<SourceStatus, std::string>> entries;
  void attach(PoseSource& source) {
    source.set_status_callback([this](SourceStatus s, std::string_view m) {
      std::lock_guard lock(mutex);
      entries.emplace_back(s, std::string(m));
    });
  }
  bool saw(SourceStatus status, std::string_view text) {
    std::lock_guard lock(mutex);
    return std::any_of(entries.begin(), entries.end(),
                       [&](const auto& e) { return e.first == status && e.second.find(text) != std::string::npos; });
  }
};

// Runs the source until a sample from past script time `until_s` has arrived (found by matching) or 20 s.
std::vector<PoseSample> run_source(OpenXrSource& source, const std::function<bool(const std::vector<PoseSample>&)>& done) {
  source.start();
  auto samples = collect(source, done, std::chrono::seconds(20));
  source.stop();
  source.drain(samples);
  return samples;
}

// What a stylus sample must equal at frame k: the world's hand (tip, orientation, button) with the grip's
// offset when the grip pose is read.
struct Truth {
  Eigen::Vector3d position_m;
  Eigen::Quaterniond orientation;
  bool pressed;
  double t_s;
};
Truth stylus_truth(const VirtualWorld& world, std::size_t k, double behind_tip_m) {
  const double t = static_cast<double>(k) / kRateHz;
  const HandState hand = world.hand(t);
  const Eigen::Vector3d direction = hand.orientation * Eigen::Vector3d::UnitX();
  return {hand.tip * kMetresPerInch - behind_tip_m * direction, hand.orientation, hand.pressed, t};
}

// The frame a sample shows: the first at or after `from` whose position and orientation match (to float
// precision) and whose button and force match that frame's or the one before (the runtime reads inputs as of
// xrSyncActions and the pose at the moment located just after it: a frame may begin in between). nullopt if
// none.
std::optional<std::size_t> match_frame(const VirtualWorld& world, const PoseSample& s, std::size_t from, std::size_t frames,
                                       double behind_tip_m, double force_scale, bool analog) {
  auto inputs_match = [&](std::size_t k) {
    const Truth t = stylus_truth(world, k, behind_tip_m);
    const double force = analog ? expected_force(t.t_s, t.pressed, force_scale) : 0.0;
    return s.pressed == t.pressed && std::abs(s.force - force) <= 2e-6;
  };
  for (std::size_t k = from; k < frames; ++k) {
    const Truth t = stylus_truth(world, k, behind_tip_m);
    if ((s.position - t.position_m).norm() > 2e-6) continue;
    if (s.orientation.angularDistance(t.orientation) > 2e-5) continue;
    if (!inputs_match(k) && !(k > 0 && inputs_match(k - 1))) continue;
    return k;
  }
  return std::nullopt;
}

std::size_t frame_count(const VirtualWorld& world) {
  return static_cast<std::size_t>(std::ceil((world.script_duration_s() + 0.5) * kRateHz)) + 1;
}

// ---- the axis convention, against the spec's words ----

TEST(OpenXrConvention, TheStylusAxisIsTheDevicesForward) {
  const Eigen::Quaterniond d = openxr_device_from_sensor();
  // The sensor's +X (the stylus) is the device's -Z (forward); +Y stays up.
  EXPECT_LT((d * Eigen::Vector3d::UnitX() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((d * Eigen::Vector3d::UnitY() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  EXPECT_EQ(openxr_result_name(-51), "XR_ERROR_RUNTIME_UNAVAILABLE");
  EXPECT_EQ(openxr_result_name(0), "XR_SUCCESS");
  EXPECT_EQ(openxr_result_name(-123456), "XrResult(-123456)");
}

// A motion written by hand: the aim pose at (0.1, 0.2, -0.3) m with the identity orientation (the device
// looks along the space's -Z, +Y up) and then turned 90 degrees about +Y (looking along -X).
TEST(OpenXrSource, AHandWrittenPoseArrivesInScanpaintsConvention) {
  OpenXrMotion motion;
  motion.profiles.emplace_back("/user/hand/right", "/interaction_profiles/valve/index_controller");
  OpenXrMotionFrame first;
  first.t_s = 0;
  first.poses.push_back({"/user/hand/right/input/aim/pose", kOpenXrAllLocationFlags, {0.1, 0.2, -0.3}, Eigen::Quaterniond::Identity()});
  first.values.emplace_back("/user/hand/right/input/trigger/value", 0.75f);
  OpenXrMotionFrame second;
  second.t_s = 0.3;
  second.poses.push_back({"/user/hand/right/input/aim/pose", kOpenXrAllLocationFlags, {0.4, 0.5, 0.6},
                          Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()))});
  second.values.emplace_back("/user/hand/right/input/trigger/value", 0.0f);
  motion.frames = {first, second};
  RuntimeFiles files(motion);
  OpenXrSource source(quick_config());
  bool seen_second = false;
  const auto samples = run_source(source, [&](const std::vector<PoseSample>& s) {
    seen_second = !s.empty() && s.back().position.x() > 0.3;
    return seen_second;
  });
  ASSERT_TRUE(seen_second) << source.status_message();
  EXPECT_EQ(source.units(), LengthUnit::m);
  std::size_t firsts = 0;
  for (const PoseSample& s : samples) {
    ASSERT_EQ(s.station, 1);
    if (s.position.x() < 0.3) {
      ++firsts;
      EXPECT_LT((s.position - Eigen::Vector3d(0.1, 0.2, -0.3)).norm(), 1e-6);
      EXPECT_LT((stylus_direction(s) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-6);
      EXPECT_LT((s.orientation * Eigen::Vector3d::UnitY() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-6);
      EXPECT_TRUE(s.pressed);
      EXPECT_NEAR(s.force, 0.75, 1e-6);
    } else {
      EXPECT_LT((s.position - Eigen::Vector3d(0.4, 0.5, 0.6)).norm(), 1e-6);
      // Turned +90 degrees about +Y, the device's -Z becomes the space's -X.
      EXPECT_LT((stylus_direction(s) - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-6);
      EXPECT_FALSE(s.pressed);
      EXPECT_EQ(s.force, 0.0f);
    }
  }
  EXPECT_GT(firsts, 0u);
}

// The runtime keeps a clock of its own (XrTime from its own epoch, not CLOCK_MONOTONIC): the source asks for
// each pose at the runtime's time for the host's now, through XR_KHR_convert_timespec_time. Checked against the
// runtime's own account (its locate log): every pose is for a moment after the source started and before
// the sample was in hand, and the runtime answered in between. A source that passed a monotonic reading as it
// is would get no valid pose (the runtime does not know a time decades away) and no sample.
TEST(OpenXrSource, LocatesAtTheRuntimesTimeForTheHostsNow) {
  OpenXrMotion motion;
  motion.profiles.emplace_back("/user/hand/right", "/interaction_profiles/valve/index_controller");
  OpenXrMotionFrame frame;
  frame.poses.push_back({"/user/hand/right/input/aim/pose", kOpenXrAllLocationFlags, {0.1, 0.2, -0.3}, Eigen::Quaterniond::Identity()});
  motion.frames = {frame};
  RuntimeFiles files(motion);
  const auto log_path = files.dir() / "locate.log";
  ::setenv("SCANPAINT_OPENXR_LOCATE_LOG", log_path.c_str(), 1);
  OpenXrSource source(quick_config());
  const auto started = std::chrono::steady_clock::now();
  const auto samples = run_source(source, [](const std::vector<PoseSample>& s) { return s.size() >= 20; });
  ::unsetenv("SCANPAINT_OPENXR_LOCATE_LOG");
  const std::vector<OpenXrLocateRecord> locates = read_openxr_locate_log(log_path);
  ASSERT_GE(samples.size(), 20u) << source.status_message();
  // Every locate was valid, so the samples and the locates pair up in order.
  ASSERT_GE(locates.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const OpenXrLocateRecord& r = locates[i];
    EXPECT_EQ(r.action, "stylus_pose");
    EXPECT_EQ(r.flags, kOpenXrAllLocationFlags);
    EXPECT_LT((samples[i].position - r.position_m).norm(), 1e-6);
    EXPECT_GT(std::abs(static_cast<double>(r.xr_time - r.monotonic_ns)), 1e17) << "the runtime's clock is its own";
    const std::chrono::steady_clock::time_point pose_for{std::chrono::nanoseconds(r.monotonic_ns)};
    const std::chrono::steady_clock::time_point answered{std::chrono::nanoseconds(r.answered_ns)};
    EXPECT_GE(pose_for, started);
    EXPECT_LE(pose_for, answered);
    EXPECT_LE(answered, samples[i].received);
  }
  EXPECT_EQ(read_openxr_locate_log(files.dir() / "no_such.log").size(), 0u);
  std::ofstream(files.dir() / "bad.log") << "stylus_pose 1 2 3 15 0.1 0.2\n";
  EXPECT_THROW(read_openxr_locate_log(files.dir() / "bad.log"), IoError);
}

// ---- the world's strokes, through each device kind ----

struct DeviceCase {
  const char* label;
  OpenXrStylusDevice device;
  OpenXrPose pose;
  OpenXrButton button;
  const char* user;
  const char* profile;
  double behind_tip_m;  // 0.05 for grip poses of hands (the motion's grip offset)
  double force_scale;
  bool analog;
};

class OpenXrDevices : public ::testing::TestWithParam<DeviceCase> {};

TEST_P(OpenXrDevices, SamplesEqualTheWorldsStylusForceAndButton) {
  const DeviceCase& dc = GetParam();
  auto world = stroke_world();
  OpenXrWorldOptions options;
  options.rate_hz = kRateHz;
  options.stylus_user_path = dc.user;
  options.stylus_profile = dc.profile;
  options.object_role = "waist";
  RuntimeFiles files(openxr_motion_from_world(*world, options));

  OpenXrConfig config = quick_config();
  config.stylus = dc.device;
  config.pose = dc.pose;
  config.button = dc.button;
  config.object_tracker_role = "waist";
  if (dc.device == OpenXrStylusDevice::vive_tracker) config.stylus_tracker_role = "handheld_object";
  if (std::string_view(dc.user) == "/user/hand/left") config.hand = OpenXrHand::left;
  OpenXrSource source(config);
  const std::size_t frames = frame_count(*world);
  // The first stroke and its lift (pressed from 0.12 s to about 0.59 s): enough to see each binding.
  const auto end_frame = static_cast<std::size_t>(0.65 * kRateHz);
  std::size_t next = 0;
  std::size_t matched = 0, pressed = 0, objects = 0;
  std::size_t last_frame = 0;
  const auto samples = run_source(source, [&](const std::vector<PoseSample>& s) {
    for (; next < s.size(); ++next) {
      const PoseSample& sample = s[next];
      if (sample.station == 2) {
        ++objects;
        continue;
      }
      auto k = match_frame(*world, sample, last_frame, frames, dc.behind_tip_m, dc.force_scale, dc.analog);
      // Stop matching on the first miss; the checks below report it.
      if (!k) return true;
      last_frame = *k;
      ++matched;
      pressed += sample.pressed ? 1 : 0;
    }
    return last_frame >= end_frame;
  });
  ASSERT_EQ(source.status(), SourceStatus::stopped) << source.status_message();
  std::size_t stylus = 0;
  for (const PoseSample& s : samples) stylus += s.station == 1 ? 1 : 0;
  // Every stylus sample (until the script ended) was one of the world's frames, in order.
  EXPECT_GE(last_frame, end_frame) << dc.label << ": " << matched << " of " << stylus << " stylus samples matched";
  EXPECT_GT(pressed, 20u);
  EXPECT_LT(pressed, matched);

  // The object's tracker on station 2: the world's object sensor at some frame, in metres, with the same turn.
  std::size_t object_checked = 0;
  for (const PoseSample& s : samples) {
    if (s.station != 2) continue;
    bool found = false;
    for (std::size_t k = 0; k < frames && !found; ++k) {
      const RigidPose truth = world->object_sensor(static_cast<double>(k) / kRateHz);
      found = (s.position - truth.position * kMetresPerInch).norm() < 2e-6 &&
              s.orientation.angularDistance(truth.orientation) < 2e-5;
    }
    EXPECT_TRUE(found) << "object sample at " << s.position.transpose();
    EXPECT_FALSE(s.pressed);
    if (++object_checked == 40) break;
  }
  EXPECT_GT(objects, 10u);
  EXPECT_EQ(source.stats().tracking_lost, 0u);
  EXPECT_EQ(source.counters().malformed, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Profiles, OpenXrDevices,
    ::testing::Values(
        DeviceCase{"index_aim_trigger", OpenXrStylusDevice::controller, OpenXrPose::aim, OpenXrButton::trigger,
                   "/user/hand/right", "/interaction_profiles/valve/index_controller", 0, 1.0, true},
        DeviceCase{"touch_grip_squeeze", OpenXrStylusDevice::controller, OpenXrPose::grip, OpenXrButton::squeeze,
                   "/user/hand/left", "/interaction_profiles/oculus/touch_controller", 0.05, 0.8, true},
        DeviceCase{"simple_aim_select", OpenXrStylusDevice::controller, OpenXrPose::aim, OpenXrButton::select,
                   "/user/hand/right", "/interaction_profiles/khr/simple_controller", 0, 0, false},
        DeviceCase{"mx_ink_tip_force", OpenXrStylusDevice::mx_ink, OpenXrPose::tip, OpenXrButton::tip, "/user/hand/right",
                   "/interaction_profiles/logitech/mx_ink_stylus_logitech", 0, 0.9, true},
        DeviceCase{"mx_ink_middle_force", OpenXrStylusDevice::mx_ink, OpenXrPose::aim, OpenXrButton::trigger,
                   "/user/hand/right", "/interaction_profiles/logitech/mx_ink_stylus_logitech", 0, 0.7, true},
        DeviceCase{"vive_tracker_squeeze", OpenXrStylusDevice::vive_tracker, OpenXrPose::grip, OpenXrButton::squeeze,
                   "/user/vive_tracker_htcx/role/handheld_object", "/interaction_profiles/htc/vive_tracker_htcx", 0, 0,
                   false}),
    [](const ::testing::TestParamInfo<DeviceCase>& param) { return std::string(param.param.label); });

// ---- faults ----

TEST(OpenXrSource, LostTrackingGivesNoSamplesAndIsCounted) {
  auto world = stroke_world();
  OpenXrWorldOptions options;
  options.rate_hz = kRateHz;
  // Orientation invalid while the position stays valid: both bits are needed.
  options.lost_spans = {{0.25, 0.5}};
  options.lost_flags = kOpenXrPositionValid | kOpenXrPositionTracked;
  RuntimeFiles files(openxr_motion_from_world(*world, options));
  OpenXrSource source(quick_config());
  const std::size_t frames = frame_count(*world);
  const auto after = static_cast<std::size_t>(0.7 * kRateHz);
  std::size_t last_frame = 0, next = 0;
  bool miss = false;
  std::vector<std::size_t> seen;
  const auto samples = run_source(source, [&](const std::vector<PoseSample>& s) {
    for (; next < s.size(); ++next) {
      auto k = match_frame(*world, s[next], last_frame, frames, 0, 1.0, true);
      if (!k) {
        miss = true;
        return true;
      }
      last_frame = *k;
      seen.push_back(*k);
    }
    return last_frame >= after;
  });
  EXPECT_FALSE(miss) << "a sample that is not one of the world's frames (the lost stretch's pose is 100 m away)";
  const auto lost_from = static_cast<std::size_t>(std::ceil(0.25 * kRateHz));
  const auto lost_to = static_cast<std::size_t>(std::ceil(0.5 * kRateHz));
  std::size_t before = 0, after_count = 0;
  for (std::size_t k : seen) {
    EXPECT_TRUE(k < lost_from || k >= lost_to) << "frame " << k << " was delivered while tracking was lost";
    before += k < lost_from ? 1 : 0;
    after_count += k >= lost_to ? 1 : 0;
  }
  for (const PoseSample& s : samples) EXPECT_LT(s.position.norm(), 10.0);
  EXPECT_GT(before, 10u);
  EXPECT_GT(after_count, 10u);
  // 0.25 s of lost frames at 300 Hz: about 75 rounds; a busy machine polls less often.
  EXPECT_GT(source.stats().tracking_lost, 10u);
  EXPECT_EQ(source.status(), SourceStatus::stopped);
}

TEST(OpenXrSource, SessionStopsLossesAndExitsAreSurvived) {
  auto world = stroke_world();
  OpenXrWorldOptions options;
  options.rate_hz = kRateHz;
  options.faults = {{0.2, OpenXrFaultKind::stopping, 0.1},
                    {0.45, OpenXrFaultKind::loss_pending, 0.15},
                    {0.7, OpenXrFaultKind::exiting, 0.1}};
  RuntimeFiles files(openxr_motion_from_world(*world, options));
  OpenXrSource source(quick_config());
  XrStatusLog log;
  log.attach(source);
  const std::size_t frames = frame_count(*world);
  const auto after = static_cast<std::size_t>(0.95 * kRateHz);
  std::size_t last_frame = 0, next = 0;
  bool miss = false;
  run_source(source, [&](const std::vector<PoseSample>& s) {
    for (; next < s.size(); ++next) {
      auto k = match_frame(*world, s[next], last_frame, frames, 0, 1.0, true);
      if (!k) {
        miss = true;
        return true;
      }
      last_frame = *k;
    }
    return last_frame >= after;
  });
  EXPECT_FALSE(miss);
  EXPECT_GE(last_frame, after) << source.status_message();
  EXPECT_TRUE(log.saw(SourceStatus::disconnected, "XR_SESSION_STATE_STOPPING"));
  EXPECT_TRUE(log.saw(SourceStatus::disconnected, "XR_SESSION_STATE_LOSS_PENDING"));
  EXPECT_TRUE(log.saw(SourceStatus::disconnected, "XR_SESSION_STATE_EXITING"));
  EXPECT_TRUE(log.saw(SourceStatus::running, "reading"));
  const OpenXrStats stats = source.stats();
  EXPECT_GE(stats.sessions_begun, 4u);
  EXPECT_GE(stats.session_losses, 3u);
  EXPECT_GE(source.counters().disconnects, 3u);
  EXPECT_GE(source.counters().reconnects, 3u);
}

TEST(OpenXrSource, AnAbsentRuntimeFailsNamingTheLoadersResult) {
  for (const bool missing_manifest : {false, true}) {
    scanpaint::test::TempDir dir;
    const auto manifest = dir / "runtime.json";
    if (!missing_manifest) {
      OpenXrMotion motion;
      write_openxr_motion(motion, dir / "motion.txt");
      write_openxr_runtime_manifest(manifest, dir / "no_such_runtime.so", dir / "motion.txt");
    }
    ::setenv("XR_RUNTIME_JSON", manifest.c_str(), 1);
    OpenXrSource source(quick_config());
    XrStatusLog log;
    log.attach(source);
    source.start();
    EXPECT_TRUE(eventually([&] { return source.status() == SourceStatus::failed; }, std::chrono::seconds(10)));
    source.stop();
    ::unsetenv("XR_RUNTIME_JSON");
    EXPECT_EQ(source.status(), SourceStatus::failed);
    const std::string message = source.status_message();
    EXPECT_NE(message.find("xrCreateInstance failed: XR_ERROR_"), std::string::npos) << message;
    EXPECT_NE(message.find("no usable OpenXR runtime"), std::string::npos) << message;
    EXPECT_TRUE(log.saw(SourceStatus::failed, "xrCreateInstance"));
    EXPECT_EQ(source.counters().samples, 0u);
  }
}

TEST(OpenXrSource, ARuntimeWithoutHeadlessSessionsIsRefusedClearly) {
  OpenXrMotion motion;
  motion.extensions = std::vector<std::string>{"XR_KHR_convert_timespec_time", "XR_HTCX_vive_tracker_interaction"};
  RuntimeFiles files(motion);
  OpenXrSource source(quick_config());
  source.start();
  EXPECT_TRUE(eventually([&] { return source.status() == SourceStatus::failed; }, std::chrono::seconds(10)));
  source.stop();
  EXPECT_NE(source.status_message().find("does not offer XR_MND_headless"), std::string::npos) << source.status_message();

  // The MX Ink stylus without its extension: refused naming it.
  OpenXrMotion no_ink;
  no_ink.extensions = std::vector<std::string>{"XR_MND_headless", "XR_KHR_convert_timespec_time"};
  RuntimeFiles ink_files(no_ink);
  OpenXrConfig ink = quick_config();
  ink.stylus = OpenXrStylusDevice::mx_ink;
  ink.pose = OpenXrPose::tip;
  OpenXrSource ink_source(ink);
  ink_source.start();
  EXPECT_TRUE(eventually([&] { return ink_source.status() == SourceStatus::failed; }, std::chrono::seconds(10)));
  ink_source.stop();
  EXPECT_NE(ink_source.status_message().find("XR_LOGITECH_mx_ink_stylus_interaction"), std::string::npos)
      << ink_source.status_message();
}

TEST(OpenXrSource, UnusableConfigurationsAreRefused) {
  OpenXrConfig c;
  c.pose = OpenXrPose::tip;  // a controller has no tip pose
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
  c = {};
  c.button = OpenXrButton::tip;
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
  c = {};
  c.stylus = OpenXrStylusDevice::vive_tracker;  // aim: a tracker has only grip
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
  c.pose = OpenXrPose::grip;
  c.stylus_tracker_role = "left_hand";  // not a role
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
  c.stylus_tracker_role = "waist";
  c.object_tracker_role = "waist";
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
  c = {};
  c.poll_rate_hz = std::nan("");
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
  c = {};
  c.reference_station = 1;
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
  c = {};
  c.press_threshold = 0;
  EXPECT_THROW(OpenXrSource{c}, InvalidInput);
}

// ---- end to end: the same strokes through the Fastrak emulator and through OpenXR ----

// The world of the end-to-end test: the strokes and the object's move of stroke_world() on a finer sphere
// (2,562 vertices, edges about 0.08 of its radius), so that the painted vertex sets say something.
std::shared_ptr<VirtualWorld> fine_stroke_world() {
  WorldOptions options;
  ObjectMove move;
  move.start_s = 0.1;
  move.duration_s = 0.8;
  move.turn_deg = 10;
  move.shift_in = Eigen::Vector3d(0.5, 0, 0);
  options.scripted_move = move;
  Mesh mesh = scanpaint::test::icosphere(4);
  const Similarity mesh_from_tracker = random_placement(mesh, 3.0, 3);
  return std::make_shared<VirtualWorld>(std::move(mesh), mesh_from_tracker, two_strokes(), options);
}

double e2e_segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + u * ab - p).norm();
}

// Distance from p to the polyline through points (one point: the distance to it).
double distance_to_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points) {
  if (points.size() == 1) return (p - points.front()).norm();
  double best = INFINITY;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) best = std::min(best, e2e_segment_distance(p, points[i], points[i + 1]));
  return best;
}

// The world's pressed strokes as dense polylines (tracker frame, inches): the hand at 20 times the runtime's
// frame rate, kept wherever the button is down within 1.5 runtime frames. A device shows the tip at some moment
// of the script; OpenXR may pair a frame's button with the next frame's pose (inputs are read at
// xrSyncActions, the pose just after), so a pressed OpenXR tip may lie up to a frame beyond the pressed span.
std::vector<std::vector<Eigen::Vector3d>> truth_strokes(const VirtualWorld& world) {
  const double dt = 1 / (20 * kRateHz);
  const auto steps = static_cast<std::size_t>(std::ceil((world.script_duration_s() + 0.5) / dt)) + 1;
  std::vector<bool> pressed(steps);
  for (std::size_t i = 0; i < steps; ++i) pressed[i] = world.hand(static_cast<double>(i) * dt).pressed;
  const auto margin = static_cast<std::size_t>(std::ceil(1.5 * 20));
  std::vector<bool> near(steps, false);
  for (std::size_t i = 0; i < steps; ++i) {
    if (!pressed[i]) continue;
    for (std::size_t j = i > margin ? i - margin : 0; j < std::min(steps, i + margin + 1); ++j) near[j] = true;
  }
  std::vector<std::vector<Eigen::Vector3d>> runs;
  for (std::size_t i = 0; i < steps; ++i) {
    if (!near[i]) continue;
    if (i == 0 || !near[i - 1]) runs.emplace_back();
    runs.back().push_back(world.hand(static_cast<double>(i) * dt).tip);
  }
  return runs;
}

// A device's pressed stylus tips against the world's strokes: how many lie nearest each stroke, and the worst
// distance (inches; positions times scale).
struct StrokeFit {
  std::vector<std::size_t> per_stroke;
  double worst_in = 0;
};
StrokeFit fit_to_strokes(const std::vector<PoseSample>& samples, double scale,
                         const std::vector<std::vector<Eigen::Vector3d>>& strokes) {
  StrokeFit fit;
  fit.per_stroke.assign(strokes.size(), 0);
  for (const PoseSample& s : samples) {
    if (!s.pressed || s.station != 1) continue;
    std::size_t nearest = 0;
    double best = INFINITY;
    for (std::size_t k = 0; k < strokes.size(); ++k) {
      const double d = distance_to_polyline(s.position * scale, strokes[k]);
      if (d < best) best = d, nearest = k;
    }
    ++fit.per_stroke[nearest];
    fit.worst_in = std::max(fit.worst_in, best);
  }
  return fit;
}

// ---- painting what the devices delivered ----

// The brush both devices and the world's truth paint with: a ball (its sweep between two samples is the exact
// capsule), every vertex inside it painted (volume fill, no occlusion), opaque red over the mesh's white. A
// vertex is then painted exactly when it lies within kE2eBrushRadius of the polyline through the tips the canvas
// was given, which the test checks by brute force before it compares devices.
constexpr float kE2eBrushRadius = 0.25f;  // mesh units: the sphere's radius is 1 (3 in), so 0.75 in
// The world's truth is painted from its motion sampled at 2,400 Hz (ten runtime frames, twenty Fastrak cycles).
constexpr double kTruthRateHz = 2400;

// The world's stylus tip on the mesh at script time t: the tip relative to the object's sensor, put back where
// the object was at time 0, through the world's registration (the hidden truth at time 0).
Eigen::Vector3d world_tip_in_mesh(const VirtualWorld& world, double t) {
  const RigidPose rest = world.object_sensor(0), now = world.object_sensor(t);
  return world.mesh_from_tracker().apply(rest.apply(now.inverse().apply(world.hand(t).tip)));
}

// The world's strokes on the mesh as the curve painting is measured against: per stroke the tip every
// 1/kTruthRateHz while the button is down, widened by 1.5 runtime frames on each side (the OpenXR pairing of a
// frame's button with the next frame's pose, above).
struct TruthCurve {
  struct Point {
    Eigen::Vector3d p;
    double t_s;
  };
  std::vector<std::vector<Point>> strokes;
  //! Per stroke the first and last pressed time on the grid.
  std::vector<std::pair<double, double>> pressed;
};
TruthCurve truth_curve(const VirtualWorld& world) {
  const double dt = 1 / kTruthRateHz;
  const auto steps = static_cast<std::size_t>(std::ceil((world.script_duration_s() + 0.5) / dt)) + 1;
  const auto margin = static_cast<std::size_t>(std::ceil(1.5 * kTruthRateHz / kRateHz));
  std::vector<bool> pressed(steps), near(steps, false);
  for (std::size_t i = 0; i < steps; ++i) pressed[i] = world.hand(static_cast<double>(i) * dt).pressed;
  for (std::size_t i = 0; i < steps; ++i) {
    if (!pressed[i]) continue;
    for (std::size_t j = i > margin ? i - margin : 0; j < std::min(steps, i + margin + 1); ++j) near[j] = true;
  }
  TruthCurve curve;
  for (std::size_t i = 0; i < steps; ++i) {
    if (!near[i]) continue;
    const double t = static_cast<double>(i) * dt;
    if (i == 0 || !near[i - 1]) {
      curve.strokes.emplace_back();
      curve.pressed.emplace_back(INFINITY, -INFINITY);
    }
    curve.strokes.back().push_back({world_tip_in_mesh(world, t), t});
    if (pressed[i]) {
      curve.pressed.back().first = std::min(curve.pressed.back().first, t);
      curve.pressed.back().second = std::max(curve.pressed.back().second, t);
    }
  }
  return curve;
}

// The world itself as a sample stream, as a device would deliver it with no latency, noise or quantization:
// every 1/kTruthRateHz the object's sensor (station 2), then the stylus (station 1), both in inches.
std::vector<PoseSample> truth_samples(const VirtualWorld& world) {
  std::vector<PoseSample> out;
  const double dt = 1 / kTruthRateHz;
  for (double t = 0; t < world.script_duration_s() + 0.5; t += dt) {
    const RigidPose sensor = world.object_sensor(t);
    const HandState hand = world.hand(t);
    PoseSample reference;
    reference.t_s = t;
    reference.station = 2;
    reference.position = sensor.position;
    reference.orientation = sensor.orientation;
    out.push_back(reference);
    PoseSample stylus;
    stylus.t_s = t;
    stylus.station = 1;
    stylus.position = hand.tip;
    stylus.orientation = hand.orientation;
    stylus.pressed = hand.pressed;
    out.push_back(stylus);
  }
  return out;
}

// What a stream painted: per vertex, and the tips the canvas was given, stroke by stroke (mesh coordinates).
struct PaintedRun {
  std::vector<bool> painted;
  std::vector<std::vector<Eigen::Vector3d>> strokes;
  std::size_t painted_count() const { return static_cast<std::size_t>(std::count(painted.begin(), painted.end(), true)); }
};

Similarity similarity_of(const RigidPose& pose) {
  Similarity s;
  s.rotation = pose.orientation;
  s.translation = pose.position;
  return s;
}

// Paints a stream (positions in units of `inches_per_unit` inches) as the painter does: every sample through
// the live path with the object's sensor as its reference station (2), into a canvas on a copy of the world's
// mesh. The live path anchors at the stream's first reference sample; the registration is the world's (time 0)
// moved to that anchor, which is what the registration wizard would find from samples anchored there.
PaintedRun paint_through_live_path(const VirtualWorld& world, const std::vector<PoseSample>& samples, double inches_per_unit) {
  PaintedRun run;
  const auto first_reference = std::find_if(samples.begin(), samples.end(), [](const PoseSample& s) { return s.station == 2; });
  if (first_reference == samples.end()) return run;
  const RigidPose anchor{first_reference->position * inches_per_unit, first_reference->orientation};
  Similarity units;
  units.scale = inches_per_unit;
  const Similarity mesh_from_tracker =
      world.mesh_from_tracker() * similarity_of(world.object_sensor(0)) * similarity_of(anchor.inverse()) * units;
  Mesh mesh = world.mesh();
  mesh.colors.assign(mesh.positions.size(), Rgba8{255, 255, 255, 255});
  paint::Brush brush;
  brush.shape.kind = paint::BrushShapeKind::sphere;
  brush.shape.radius = kE2eBrushRadius;
  brush.fill = paint::Fill::volume;
  brush.occlusion = paint::Occlusion::none;
  brush.source = std::make_shared<paint::SolidColor>(Rgba8{255, 0, 0, 255});
  {
    paint::Canvas canvas(mesh, brush);
    paint::LiveConfig config;
    config.reference_station = 2;
    paint::LivePath live(config);
    bool open = false;
    paint::CallbackSink sink(
        [&](const paint::BrushPose& pose) {
          if (!open) run.strokes.emplace_back();
          open = true;
          run.strokes.back().push_back(pose.tip.cast<double>());
          canvas.paint(pose);
        },
        [&] {
          open = false;
          canvas.end_stroke();
        });
    for (const PoseSample& s : samples) live.feed(s, mesh_from_tracker, sink);
    sink.end_stroke();
  }
  run.painted.resize(mesh.positions.size());
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) run.painted[v] = mesh.colors[v].g != 255;
  return run;
}

// Per vertex, its distance to the tips a run painted (the polyline of each stroke).
std::vector<double> distances_to_run(const Mesh& mesh, const PaintedRun& run) {
  std::vector<double> d(mesh.positions.size(), INFINITY);
  for (std::size_t v = 0; v < d.size(); ++v)
    for (const auto& stroke : run.strokes) d[v] = std::min(d[v], distance_to_polyline(mesh.positions[v].cast<double>(), stroke));
  return d;
}

// How a run's painted path lies against the world's curve. h bounds both ways (mesh units): every point of the
// painted path is within h of the curve, and every curve point within a span the run covers is within h of the
// painted path. Only sampling times make h more than float precision: the chord between two samples (tiny at
// these rates, larger over a gap a held-up thread left), and for the Fastrak the object's motion between its
// reference record and its stylus record (a cycle apart, while the object turns). Each painted stroke covers
// the script-time span from the curve point nearest its first tip to the one nearest its last.
struct PathFit {
  double h = 0;
  struct Span {
    std::size_t stroke;
    double from_s, to_s;
  };
  std::vector<Span> spans;
  std::string problem;
  bool covers(std::size_t stroke, double t) const {
    return std::any_of(spans.begin(), spans.end(), [&](const Span& s) { return s.stroke == stroke && t >= s.from_s && t <= s.to_s; });
  }
  //! Seconds of the stroke's pressed span the run covers.
  double covered_s(std::size_t stroke, std::pair<double, double> pressed) const {
    double total = 0;  // the run's spans on one stroke do not overlap (its strokes follow one another)
    for (const Span& s : spans)
      if (s.stroke == stroke) total += std::max(0.0, std::min(s.to_s, pressed.second) - std::max(s.from_s, pressed.first));
    return total;
  }
};
PathFit fit_path(const PaintedRun& run, const TruthCurve& curve) {
  PathFit fit;
  auto nearest = [&](const Eigen::Vector3d& p) {
    std::pair<std::size_t, double> best{0, 0};
    double best_d = INFINITY;
    for (std::size_t k = 0; k < curve.strokes.size(); ++k)
      for (const auto& c : curve.strokes[k])
        if (const double d = (c.p - p).norm(); d < best_d) best_d = d, best = {k, c.t_s};
    return best;
  };
  std::vector<std::vector<Eigen::Vector3d>> polylines;
  for (const auto& stroke : curve.strokes) {
    polylines.emplace_back();
    for (const auto& c : stroke) polylines.back().push_back(c.p);
  }
  std::vector<std::size_t> on_stroke;
  for (const auto& stroke : run.strokes) {
    const auto [k, from] = nearest(stroke.front());
    const auto [k_last, to] = nearest(stroke.back());
    if (k != k_last || to < from) fit.problem = "a painted stroke that does not follow one of the world's strokes";
    fit.spans.push_back({k, from, to});
    on_stroke.push_back(k);
    // The painted path, every 1e-3 mesh units along each segment, against the curve.
    for (std::size_t i = 0; i < stroke.size(); ++i) {
      const Eigen::Vector3d a = stroke[i], b = i + 1 < stroke.size() ? stroke[i + 1] : stroke[i];
      const auto n = static_cast<std::size_t>(std::ceil((b - a).norm() / 1e-3));
      for (std::size_t j = 0; j <= n; ++j) {
        const Eigen::Vector3d p = n ? a + (b - a) * (static_cast<double>(j) / static_cast<double>(n)) : a;
        fit.h = std::max(fit.h, distance_to_polyline(p, polylines[k]));
      }
    }
  }
  // The curve within the covered spans against the painted path.
  for (std::size_t k = 0; k < curve.strokes.size(); ++k) {
    for (const auto& c : curve.strokes[k]) {
      if (!fit.covers(k, c.t_s)) continue;
      double d = INFINITY;
      for (std::size_t s = 0; s < run.strokes.size(); ++s)
        if (on_stroke[s] == k) d = std::min(d, distance_to_polyline(c.p, run.strokes[s]));
      fit.h = std::max(fit.h, d);
    }
  }
  return fit;
}

// The vertices one run painted and another did not, each explained or not by sampling times. Let X paint v and
// Y not: d_X(v) <= r < d_Y(v). The nearest point p of X's path has a curve point c within h_X (c on the curve at
// time tau). If Y covers tau, a point of Y's path lies within h_Y of c, so d_Y(v) <= r + h_X + h_Y: v lies in
// the band of width h_X + h_Y outside Y's brush boundary. If Y does not cover tau, v lies within r + h_X of a
// curve point that X covered and Y did not: one run started or ended its stroke earlier or later than the
// other (a device's first and last pressed samples fall where its sampling times fall). Any other difference
// is a fault. kE2eSlack (mesh units, 0.009 in) covers the 1e-3 steps h is measured in, the curve's grid
// spacing (at most 10 in/s / 2,400 Hz during a lift: 0.0014 units) and float rounding.
constexpr double kE2eSlack = 3e-3;
struct Difference {
  std::size_t boundary = 0, ends = 0, unexplained = 0;
  std::string first_unexplained;
};
Difference explain_difference(const Mesh& mesh, const TruthCurve& curve, const PaintedRun& x, const PathFit& fx,
                              const std::vector<double>& dx, const PaintedRun& y, const PathFit& fy,
                              const std::vector<double>& dy) {
  Difference out;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (x.painted[v] == y.painted[v]) continue;
    const bool by_x = x.painted[v];
    const PathFit& fp = by_x ? fx : fy;  // the run that painted v
    const PathFit& fq = by_x ? fy : fx;  // the one that did not
    const double d_other = by_x ? dy[v] : dx[v];
    if (d_other <= kE2eBrushRadius + fp.h + fq.h + kE2eSlack) {
      ++out.boundary;
      continue;
    }
    const Eigen::Vector3d p = mesh.positions[v].cast<double>();
    double to_ends = INFINITY;
    for (std::size_t k = 0; k < curve.strokes.size(); ++k)
      for (const auto& c : curve.strokes[k])
        if (fp.covers(k, c.t_s) && !fq.covers(k, c.t_s)) to_ends = std::min(to_ends, (c.p - p).norm());
    if (to_ends <= kE2eBrushRadius + fp.h + kE2eSlack) {
      ++out.ends;
      continue;
    }
    if (out.unexplained++ == 0)
      out.first_unexplained = "vertex " + std::to_string(v) + " at " + std::to_string(d_other) + " from the other run's path, " +
                              std::to_string(to_ends) + " from the stroke ends only one run covered";
  }
  return out;
}

TEST(OpenXrEndToEnd, PaintsTheVerticesTheFastrakEmulatorPaints) {
  auto world = fine_stroke_world();
  // OpenXR: the world's hand as an Index controller's aim pose, the object's sensor as a VIVE tracker (waist).
  OpenXrWorldOptions options;
  options.rate_hz = kRateHz;
  options.object_role = "waist";
  RuntimeFiles files(openxr_motion_from_world(*world, options));
  OpenXrConfig xr_config = quick_config();
  xr_config.object_tracker_role = "waist";
  OpenXrSource openxr(xr_config);

  // Fastrak: the same world, no noise, binary records (1e-4 in resolution), 120 Hz shared by the stylus and
  // the object's sensor (station 2).
  VirtualFastrakConfig device;
  device.noise_in = 0;
  device.noise_deg = 0;
  device.reference_sensor = true;
  test_rig::EmulatorRig rig(world, device);
  FastrakConfig fastrak_config = rig.driver_config();
  fastrak_config.stations = {1, 2};
  FastrakSource fastrak(fastrak_config);

  openxr.start();
  fastrak.start();
  const auto strokes = truth_strokes(*world);
  ASSERT_EQ(strokes.size(), 2u);
  std::vector<PoseSample> xr_samples, fastrak_samples;
  // OpenXR's script clock starts at its first session, the Fastrak's at the driver's first request; both run in
  // real time. Wait for the Fastrak's script to end and for OpenXR to have lifted after its second stroke (on a
  // loaded machine its session may start late), then a little more. How many samples arrive is never asked
  // for: both run in real time, and on a loaded machine a device thread held up for a moment drops some.
  std::size_t xr_seen = 0, xr_on_last_stroke = 0;
  bool xr_lifted = false;
  auto xr_finished = [&] {
    for (; xr_seen < xr_samples.size(); ++xr_seen) {
      const PoseSample& s = xr_samples[xr_seen];
      if (s.station != 1) continue;
      const Eigen::Vector3d tip = s.position / kMetresPerInch;
      if (s.pressed && distance_to_polyline(tip, strokes.back()) < distance_to_polyline(tip, strokes.front()))
        ++xr_on_last_stroke;
      xr_lifted = xr_on_last_stroke >= 5 && !s.pressed;
    }
    return xr_lifted;
  };
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < give_up && !(rig.device().script_finished() && xr_finished())) {
    openxr.drain(xr_samples);
    fastrak.drain(fastrak_samples);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  fastrak.stop();
  openxr.stop();
  openxr.drain(xr_samples);
  fastrak.drain(fastrak_samples);
  ASSERT_TRUE(rig.device().script_finished());
  ASSERT_TRUE(xr_finished()) << openxr.status_message();

  // The tips: every pressed tip of each device lies on the world's strokes, to the Fastrak's resolution
  // (1e-4 in) plus the chord of the truth sampled at 4.8 kHz, and each device pressed on both strokes.
  const StrokeFit xr_fit = fit_to_strokes(xr_samples, 1 / kMetresPerInch, strokes);
  const StrokeFit fastrak_fit = fit_to_strokes(fastrak_samples, 1.0, strokes);
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    EXPECT_GE(xr_fit.per_stroke[k], 5u) << "OpenXR tips on stroke " << k;
    EXPECT_GE(fastrak_fit.per_stroke[k], 5u) << "Fastrak tips on stroke " << k;
  }
  EXPECT_LT(xr_fit.worst_in, 0.002) << "inches";
  EXPECT_LT(fastrak_fit.worst_in, 0.002) << "inches";

  // The paint: both recorded streams and the world's own motion, each through the live path into a canvas on
  // the same mesh.
  const Mesh& mesh = world->mesh();
  const TruthCurve curve = truth_curve(*world);
  ASSERT_EQ(curve.strokes.size(), 2u);
  struct Run {
    const char* name;
    PaintedRun run;
    PathFit fit;
    std::vector<double> distance;
  };
  std::vector<Run> runs;
  runs.push_back({"truth", paint_through_live_path(*world, truth_samples(*world), 1.0), {}, {}});
  runs.push_back({"OpenXR", paint_through_live_path(*world, xr_samples, 1 / kMetresPerInch), {}, {}});
  runs.push_back({"Fastrak", paint_through_live_path(*world, fastrak_samples, 1.0), {}, {}});
  for (Run& r : runs) {
    SCOPED_TRACE(r.name);
    ASSERT_FALSE(r.run.strokes.empty());
    r.fit = fit_path(r.run, curve);
    r.distance = distances_to_run(mesh, r.run);
    EXPECT_EQ(r.fit.problem, "");
    // The engine against the closed form: painted exactly when within the brush's radius of the painted path.
    std::size_t wrong = 0;
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
      if (r.run.painted[v] ? r.distance[v] > kE2eBrushRadius + 1e-4 : r.distance[v] < kE2eBrushRadius - 1e-4) ++wrong;
    EXPECT_EQ(wrong, 0u) << "vertices the canvas painted (or not) against their distance to the path";
    EXPECT_GT(r.run.painted_count(), 100u);
    // The path lies on the world's strokes: h is sampling-time effects only (float precision for the truth),
    // and each run covers most of each stroke (the rest is where its first and last pressed samples fell).
    EXPECT_LT(r.fit.h, 0.05) << "mesh units";
    for (std::size_t k = 0; k < curve.strokes.size(); ++k)
      EXPECT_GE(r.fit.covered_s(k, curve.pressed[k]), 0.5 * (curve.pressed[k].second - curve.pressed[k].first)) << "stroke " << k;
  }
  EXPECT_LT(runs[0].fit.h, 1e-4) << "the truth's own path is the curve";
  for (const auto& [a, b] : {std::pair{1, 0}, std::pair{2, 0}, std::pair{1, 2}}) {
    const Run& x = runs[static_cast<std::size_t>(a)];
    const Run& y = runs[static_cast<std::size_t>(b)];
    const Difference d = explain_difference(mesh, curve, x.run, x.fit, x.distance, y.run, y.fit, y.distance);
    EXPECT_EQ(d.unexplained, 0u) << x.name << " against " << y.name << ": " << d.first_unexplained << " (h " << x.fit.h
                                 << ", " << y.fit.h << ")";
    ::testing::Test::RecordProperty(std::string(x.name) + "_vs_" + y.name,
                                    std::to_string(d.boundary) + " at the brush boundary, " + std::to_string(d.ends) +
                                        " at stroke ends, of " + std::to_string(x.run.painted_count()) + " and " +
                                        std::to_string(y.run.painted_count()) + " painted");
  }
}

}  // namespace
}  // namespace scanpaint::tracking
