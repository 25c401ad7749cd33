// OpenXrSource through the real Khronos loader (libopenxr_loader 1.0.20) and scanpaint's test runtime
// (src/tracking/openxr_test_runtime/), named by a manifest through XR_RUNTIME_JSON. The runtime plays a motion
// file written from the virtual world; the truth the samples are checked against is the world itself (its
// hand at the motion's frame times, in metres) and the force's closed form, not the file.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <numbers>
#include <thread>

#include "core/errors.h"
#include "emulator_rig.h"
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

// Distance from p to the polyline through points.
double distance_to_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points) {
  double best = INFINITY;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector3d a = points[i], ab = points[i + 1] - points[i];
    const double len2 = ab.squaredNorm();
    const double u = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + u * ab - p).norm());
  }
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

// A device's pressed tips against the world's strokes: how many lie nearest each stroke, and the worst distance
// (inches; positions times scale).
struct StrokeFit {
  std::vector<std::size_t> per_stroke;
  double worst_in = 0;
};
StrokeFit fit_to_strokes(const std::vector<PoseSample>& samples, double scale,
                         const std::vector<std::vector<Eigen::Vector3d>>& strokes) {
  StrokeFit fit;
  fit.per_stroke.assign(strokes.size(), 0);
  for (const PoseSample& s : samples) {
    if (!s.pressed) continue;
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

TEST(OpenXrEndToEnd, TheTipsEqualThoseOfTheFastrakEmulatorAfterUnits) {
  auto world = stroke_world();
  // OpenXR: the world's hand as an Index controller's aim pose.
  OpenXrWorldOptions options;
  options.rate_hz = kRateHz;
  RuntimeFiles files(openxr_motion_from_world(*world, options));
  OpenXrSource openxr(quick_config());

  // Fastrak: the same world, no noise, binary records (1e-4 in resolution), 120 Hz.
  VirtualFastrakConfig device;
  device.noise_in = 0;
  device.noise_deg = 0;
  test_rig::EmulatorRig rig(world, device);
  FastrakSource fastrak(rig.driver_config());

  openxr.start();
  fastrak.start();
  const auto strokes = truth_strokes(*world);
  ASSERT_EQ(strokes.size(), 2u);
  std::vector<PoseSample> xr_samples, fastrak_samples;
  // OpenXR's script clock starts at its first session, the Fastrak's at the driver's first request; both run in
  // real time. Wait for the Fastrak's script to end and for OpenXR to have lifted after its second stroke (on a
  // loaded machine its session may start late), then a little more.
  std::size_t xr_seen = 0, xr_on_last_stroke = 0;
  auto xr_finished = [&] {
    for (; xr_seen < xr_samples.size(); ++xr_seen) {
      const PoseSample& s = xr_samples[xr_seen];
      const Eigen::Vector3d tip = s.position / kMetresPerInch;
      if (s.pressed && distance_to_polyline(tip, strokes.back()) < distance_to_polyline(tip, strokes.front()))
        ++xr_on_last_stroke;
    }
    return xr_on_last_stroke >= 5 && !xr_samples.back().pressed;
  };
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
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

  ASSERT_GT(fastrak_samples.size(), 20u);
  ASSERT_GT(xr_samples.size(), 20u) << openxr.status_message();
  // Every pressed tip of each device lies on the world's strokes, so on the other's: to the Fastrak's
  // resolution (1e-4 in) plus the chord of the truth sampled at 4.8 kHz; and each device painted both strokes.
  // Each is compared with the truth, not with the other's samples, and how many samples arrive is not asked
  // for: both run in real time, and on a loaded machine a device thread held up for a moment drops samples
  // (a gap whose chord cuts inside the sphere, or a lift missed), which says nothing about the tips it did
  // report.
  const StrokeFit xr_fit = fit_to_strokes(xr_samples, 1 / kMetresPerInch, strokes);
  const StrokeFit fastrak_fit = fit_to_strokes(fastrak_samples, 1.0, strokes);
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    EXPECT_GE(xr_fit.per_stroke[k], 5u) << "OpenXR tips on stroke " << k;
    EXPECT_GE(fastrak_fit.per_stroke[k], 5u) << "Fastrak tips on stroke " << k;
  }
  EXPECT_LT(xr_fit.worst_in, 0.002) << "inches";
  EXPECT_LT(fastrak_fit.worst_in, 0.002) << "inches";
}

}  // namespace
}  // namespace scanpaint::tracking
