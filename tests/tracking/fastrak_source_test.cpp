// The Fastrak driver against the virtual Fastrak over a real pseudo-terminal, end to end: samples match the
// records the device wrote and the hidden truth within the tracker's noise, in every format and mode;
// faults are survived; disconnects are followed by reconnection.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "core/errors.h"
#include "emulator_rig.h"
#include "tracking/object_reference.h"

namespace scanpaint::tracking {
namespace {

using test_rig::collect;
using test_rig::EmulatorRig;
using test_rig::eventually;
using test_rig::sphere_world;

constexpr double kInchesPerUnit = 3.0;  // sphere_world's scale

HandScript touch_script(std::vector<std::uint32_t> vertices) {
  HandScript h;
  h.kind = HandScript::Kind::pairs;
  h.pair_vertices = std::move(vertices);
  h.approach_s = 0.1;
  h.dwell_s = 0.25;
  h.lift_s = 0.1;
  return h;
}

VirtualFastrakConfig fast_device() {
  VirtualFastrakConfig c;
  c.rate_hz = 240;
  c.baud = 0;
  return c;
}

// Runs of pressed samples: one per touch.
std::vector<std::vector<PoseSample>> pressed_runs(const std::vector<PoseSample>& samples) {
  std::vector<std::vector<PoseSample>> runs;
  bool in_run = false;
  for (const auto& s : samples) {
    if (s.pressed && !in_run) runs.emplace_back();
    if (s.pressed) runs.back().push_back(s);
    in_run = s.pressed;
  }
  return runs;
}

// The driver and the device stopped in the order that loses least, and what each saw.
struct Session {
  std::vector<PoseSample> samples;
  std::vector<Emission> emissions;
  std::size_t written_when_done = 0;  // records the device had written when its script ended
  SourceCounters counters;
};

//! Runs until the device's script is done. With every_record, also waits until the driver has delivered
//! as many samples as the device had written by then (a busy machine may make the driver lag behind).
Session run_until_script_done(EmulatorRig& rig, FastrakSource& driver, bool every_record = true) {
  Session s;
  driver.start();
  s.samples = collect(driver, [&](const std::vector<PoseSample>&) { return rig.device().script_finished(); });
  s.written_when_done = rig.emissions().size();
  if (every_record) eventually([&] { return driver.counters().samples >= s.written_when_done; });
  driver.stop();
  driver.drain(s.samples);
  // Stopped first, so that the device has reported every record it wrote.
  rig.device().stop();
  s.emissions = rig.emissions();
  s.counters = driver.counters();
  return s;
}

struct Case {
  fastrak::Format format;
  bool continuous;
  std::vector<int> list;
  const char* name;
};

class DriverEndToEnd : public ::testing::TestWithParam<Case> {};

TEST_P(DriverEndToEnd, SamplesMatchTheRecordsAndTheHiddenTruth) {
  const Case c = GetParam();
  const std::vector<std::uint32_t> vertices{0, 17, 60, 121};
  auto world = sphere_world(touch_script(vertices));
  EmulatorRig rig(world, fast_device());
  FastrakConfig config = rig.driver_config();
  config.format = c.format;
  config.continuous = c.continuous;
  config.poll_rate_hz = 100;
  config.output_list = c.list;
  FastrakSource driver(config);
  const Session s = run_until_script_done(rig, driver);

  // Counts depend on how busy the machine is (the device skips cycles it is late for): bounds are loose.
  ASSERT_GE(s.samples.size(), 60u);
  ASSERT_LE(s.samples.size(), s.emissions.size());
  // Nothing lost: every record written while the script ran became a sample.
  EXPECT_GE(s.samples.size(), s.written_when_done);
  EXPECT_EQ(s.counters.bytes_discarded, 0u);
  EXPECT_EQ(s.counters.malformed, 0u);
  EXPECT_EQ(rig.device().stats().rejected_commands, 0u);

  const bool ascii = c.format == fastrak::Format::ascii;
  const double quantum_in = ascii ? 0.0051 : 1e-4;
  double sum_sq = 0;
  double max_angle = 0;
  for (std::size_t i = 0; i < s.samples.size(); ++i) {
    const PoseSample& got = s.samples[i];
    const Emission& sent = s.emissions[i];
    ASSERT_EQ(got.station, 1);
    // Exactly what the device sent, to the resolution of the format...
    EXPECT_LT((got.position - sent.reported_position_in).cwiseAbs().maxCoeff(), quantum_in) << i;
    EXPECT_LT(got.orientation.angularDistance(sent.reported_orientation), 5e-4) << i;
    EXPECT_EQ(got.pressed, sent.pressed) << i;
    EXPECT_EQ(got.status, 0u);
    // ...and within the noise of the truth.
    sum_sq += (got.position - sent.true_position_in).squaredNorm();
    max_angle = std::max(max_angle, got.orientation.angularDistance(sent.true_orientation));
  }
  const double rms_per_axis = std::sqrt(sum_sq / (3.0 * static_cast<double>(s.samples.size())));
  EXPECT_GT(rms_per_axis, 0.02);
  EXPECT_LT(rms_per_axis, 0.04);
  EXPECT_LT(max_angle * 180 / 3.14159265358979, 1.5);

  // The hidden truth, independently of the device's bookkeeping: each touch lands on its vertex.
  const auto runs = pressed_runs(s.samples);
  ASSERT_EQ(runs.size(), vertices.size());
  const Mesh& mesh = world->mesh();
  for (std::size_t k = 0; k < runs.size(); ++k) {
    EXPECT_GE(runs[k].size(), 3u);
    const Eigen::Vector3d vertex = mesh.positions[vertices[k]].cast<double>();
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& sample : runs[k]) {
      const Eigen::Vector3d on_mesh = world->mesh_from_tracker().apply(sample.position);
      EXPECT_LT((on_mesh - vertex).norm() * kInchesPerUnit, 0.2) << "touch " << k;
      mean += on_mesh;
      // The stylus points into the ball, leaning at most 30 degrees from the inward normal.
      const Eigen::Vector3d direction = world->mesh_from_tracker().apply_direction(stylus_direction(sample));
      EXPECT_LT(direction.dot(vertex.normalized()), -0.85);
    }
    mean /= static_cast<double>(runs[k].size());
    EXPECT_LT((mean - vertex).norm() * kInchesPerUnit, 0.03) << "touch " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(
    FormatsAndModes, DriverEndToEnd,
    ::testing::Values(Case{fastrak::Format::ascii, true, fastrak::driver_output_list(), "AsciiContinuous"},
                      Case{fastrak::Format::binary, true, fastrak::driver_output_list(), "BinaryContinuous"},
                      Case{fastrak::Format::binary, false, fastrak::driver_output_list(), "BinaryPolled"},
                      Case{fastrak::Format::ascii, false, {2, 4, 16, 1}, "AsciiPolledEuler"},
                      Case{fastrak::Format::binary, true, {2, 0, 5, 6, 7, 16, 1}, "BinaryCosines"}),
    [](const ::testing::TestParamInfo<Case>& param_info) { return std::string(param_info.param.name); });

TEST(FastrakDriver, TipOffsetCommandMakesTheDeviceReportTheTip) {
  const std::vector<std::uint32_t> vertices{5, 90};
  auto world = sphere_world(touch_script(vertices));
  VirtualFastrakConfig device = fast_device();
  device.stylus_tip_offset_in = Eigen::Vector3d(3.5, 0.2, -0.1);
  device.factory_tip_offset_in = Eigen::Vector3d::Zero();
  EmulatorRig rig(world, device);
  FastrakConfig config = rig.driver_config();
  config.tip_offset = device.stylus_tip_offset_in;
  FastrakSource driver(config);
  const Session s = run_until_script_done(rig, driver);
  const auto runs = pressed_runs(s.samples);
  ASSERT_EQ(runs.size(), vertices.size());
  for (std::size_t k = 0; k < runs.size(); ++k) {
    for (const auto& sample : runs[k]) {
      const Eigen::Vector3d on_mesh = world->mesh_from_tracker().apply(sample.position);
      EXPECT_LT((on_mesh - world->mesh().positions[vertices[k]].cast<double>()).norm() * kInchesPerUnit, 0.2);
    }
  }
  EXPECT_EQ(rig.device().stats().rejected_commands, 0u);
}

TEST(FastrakDriver, CentimetresAreInchesTimesTwoPointFiveFour) {
  auto world = sphere_world(touch_script({3}));
  EmulatorRig rig(world, fast_device());
  FastrakConfig config = rig.driver_config();
  config.units = LengthUnit::cm;
  FastrakSource driver(config);
  EXPECT_EQ(driver.units(), LengthUnit::cm);
  const Session s = run_until_script_done(rig, driver);
  ASSERT_GE(s.samples.size(), 50u);
  for (std::size_t i = 0; i < s.samples.size(); ++i) {
    EXPECT_LT((s.samples[i].position - 2.54 * s.emissions[i].reported_position_in).cwiseAbs().maxCoeff(), 1e-3);
  }
}

class DriverUnderFaults : public ::testing::TestWithParam<fastrak::Format> {};

TEST_P(DriverUnderFaults, ResynchronizesAndNeverInventsASample) {
  HandScript scan;
  scan.kind = HandScript::Kind::scan;
  scan.scan_count = 500;
  scan.scan_point_s = 1.0 / 300;
  auto world = sphere_world(scan);
  VirtualFastrakConfig device = fast_device();
  device.rate_hz = 300;
  device.faults = parse_fault_plan("garbage=0.3,drop=0.05,truncate=0.05,error=0.05");
  EmulatorRig rig(world, device);
  FastrakConfig config = rig.driver_config();
  config.format = GetParam();
  FastrakSource driver(config);
  const Session s = run_until_script_done(rig, driver, false);

  std::vector<Emission> whole;
  for (const auto& e : s.emissions) {
    if (!e.truncated) whole.push_back(e);
  }
  const double quantum_in = GetParam() == fastrak::Format::ascii ? 0.0051 : 1e-4;
  std::size_t next = 0, matched = 0, with_error = 0, skipped = 0;
  for (const auto& got : s.samples) {
    // The sample must be one of the records the device sent, in order.
    std::size_t k = next;
    while (k < whole.size() && ((got.position - whole[k].reported_position_in).cwiseAbs().maxCoeff() >= quantum_in ||
                                got.orientation.angularDistance(whole[k].reported_orientation) >= 5e-4)) {
      ++k;
    }
    ASSERT_LT(k, whole.size()) << "a sample the device never sent";
    skipped += k - next;
    EXPECT_EQ(got.status, whole[k].error_code == ' ' ? 0u : static_cast<std::uint32_t>(whole[k].error_code));
    EXPECT_EQ(got.pressed, whole[k].pressed);
    with_error += got.status ? 1 : 0;
    next = k + 1;
    ++matched;
  }
  ASSERT_GE(matched, 100u);
  // Whole records lost only next to a fault (a false start that swallowed one), and rarely.
  EXPECT_LE(skipped, matched / 50);
  EXPECT_GT(s.counters.resyncs, 0u);
  EXPECT_GT(s.counters.bytes_discarded, 0u);
  EXPECT_GT(with_error, 0u);
  EXPECT_EQ(s.counters.device_errors, with_error);
}

INSTANTIATE_TEST_SUITE_P(Formats, DriverUnderFaults, ::testing::Values(fastrak::Format::ascii, fastrak::Format::binary));

struct StatusLog {
  std::mutex mutex;
  std::vector<SourceStatus> seen;
  void operator()(SourceStatus s, std::string_view) {
    std::lock_guard lock(mutex);
    if (seen.empty() || seen.back() != s) seen.push_back(s);
  }
  std::vector<SourceStatus> get() {
    std::lock_guard lock(mutex);
    return seen;
  }
};

bool appears_in_order(const std::vector<SourceStatus>& seen, std::initializer_list<SourceStatus> wanted) {
  auto it = seen.begin();
  for (SourceStatus w : wanted) {
    it = std::find(it, seen.end(), w);
    if (it == seen.end()) return false;
    ++it;
  }
  return true;
}

TEST(FastrakDriver, ReconnectsAfterADisconnect) {
  auto world = sphere_world(HandScript{});
  VirtualFastrakConfig device = fast_device();
  device.faults = parse_fault_plan("disconnect=0.4:0.6");
  EmulatorRig rig(world, device);
  FastrakSource driver(rig.driver_config());
  auto log = std::make_shared<StatusLog>();
  driver.set_status_callback([log](SourceStatus s, std::string_view m) { (*log)(s, m); });
  driver.start();
  std::size_t after = 0;
  collect(driver, [&](const std::vector<PoseSample>&) {
    if (driver.counters().reconnects == 0) return false;
    return ++after > 50;  // samples keep coming after the reconnection
  });
  driver.stop();
  const auto c = driver.counters();
  EXPECT_EQ(c.disconnects, 1u);
  EXPECT_EQ(c.reconnects, 1u);
  EXPECT_GT(after, 50u);
  EXPECT_EQ(rig.device().stats().disconnects, 1u);
  EXPECT_TRUE(appears_in_order(log->get(), {SourceStatus::connecting, SourceStatus::running, SourceStatus::disconnected,
                                            SourceStatus::running, SourceStatus::stopped}));
}

TEST(FastrakDriver, ReinitializesADeviceThatFellSilent) {
  auto world = sphere_world(HandScript{});
  VirtualFastrakConfig device = fast_device();
  device.faults = parse_fault_plan("reset=0.3");
  EmulatorRig rig(world, device);
  FastrakConfig config = rig.driver_config();
  config.silence_timeout = std::chrono::milliseconds(300);
  FastrakSource driver(config);
  auto log = std::make_shared<StatusLog>();
  driver.set_status_callback([log](SourceStatus s, std::string_view m) { (*log)(s, m); });
  driver.start();
  std::size_t after = 0;
  collect(driver, [&](const std::vector<PoseSample>&) {
    const auto seen = log->get();
    if (std::find(seen.begin(), seen.end(), SourceStatus::stalled) == seen.end()) return false;
    return ++after > 50;
  });
  driver.stop();
  EXPECT_GT(after, 50u);
  EXPECT_TRUE(appears_in_order(log->get(), {SourceStatus::running, SourceStatus::stalled, SourceStatus::running}));
  EXPECT_EQ(driver.counters().disconnects, 0u);
}

TEST(FastrakDriver, MissingPortIsReportedAndRetriedUntilStopped) {
  scanpaint::test::TempDir dir;
  FastrakConfig config;
  config.port = dir / "no-such-port";
  config.reconnect_initial = std::chrono::milliseconds(20);
  FastrakSource driver(config);
  std::mutex m;
  std::string message;
  driver.set_status_callback([&](SourceStatus s, std::string_view text) {
    std::lock_guard lock(m);
    if (s == SourceStatus::disconnected) message = text;
  });
  driver.start();
  ASSERT_TRUE(eventually([&] { return driver.status() == SourceStatus::disconnected; }));
  driver.stop();
  EXPECT_EQ(driver.status(), SourceStatus::stopped);
  std::lock_guard lock(m);
  EXPECT_NE(message.find("no-such-port"), std::string::npos) << message;
}

TEST(FastrakDriver, RejectsUnusableConfigurations) {
  FastrakConfig c;
  c.port = "/dev/null";
  c.stations = {};
  EXPECT_THROW(FastrakSource{c}, InvalidInput);
  c.stations = {1, 5};
  EXPECT_THROW(FastrakSource{c}, InvalidInput);
  c.stations = {1};
  c.output_list = {4, 1};
  EXPECT_THROW(FastrakSource{c}, InvalidInput);
  c.output_list = {2, 16, 1};
  EXPECT_THROW(FastrakSource{c}, InvalidInput);
  c.output_list = fastrak::driver_output_list();
  c.units = LengthUnit::mm;
  EXPECT_THROW(FastrakSource{c}, InvalidInput);
  c.units = LengthUnit::in;
  c.baud = 12345;
  EXPECT_THROW(FastrakSource{c}, InvalidInput);
}

TEST(FastrakDriver, ObjectSensorKeepsPaintedPositionsWhenTheObjectMoves) {
  const std::vector<std::uint32_t> vertices{0, 40, 80, 120, 150};
  WorldOptions moving;
  moving.move_object = true;
  auto world = sphere_world(touch_script(vertices), moving);
  VirtualFastrakConfig device = fast_device();
  device.reference_sensor = true;
  EmulatorRig rig(world, device);
  FastrakConfig config = rig.driver_config();
  config.stations = {1, 2};
  FastrakSource driver(config);
  const Session s = run_until_script_done(rig, driver);

  ObjectReference reference;
  std::vector<PoseSample> anchored, raw;
  for (const auto& sample : s.samples) {
    if (sample.station == 1) raw.push_back(sample);
    if (auto out = reference.process(sample)) anchored.push_back(*out);
  }
  const auto anchored_runs = pressed_runs(anchored);
  const auto raw_runs = pressed_runs(raw);
  ASSERT_EQ(anchored_runs.size(), vertices.size());
  ASSERT_EQ(raw_runs.size(), vertices.size());
  // Registration was made with the object where it started; painting maps anchored samples through it.
  const Similarity& mesh_from_tracker = world->mesh_from_tracker();
  double worst_raw_in = 0;
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    const Eigen::Vector3d vertex = world->mesh().positions[vertices[k]].cast<double>();
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& sample : anchored_runs[k]) {
      EXPECT_NE(sample.status & pose_status::kRelativeToReference, 0u);
      const Eigen::Vector3d painted = mesh_from_tracker.apply(sample.position);
      // The stylus's noise, the reference sensor's noise and its orientation noise over a ~5 in lever.
      EXPECT_LT((painted - vertex).norm() * kInchesPerUnit, 0.45) << "touch " << k;
      mean += painted;
    }
    mean /= static_cast<double>(anchored_runs[k].size());
    EXPECT_LT((mean - vertex).norm() * kInchesPerUnit, 0.2) << "touch " << k;
    const Eigen::Vector3d raw_painted = mesh_from_tracker.apply(raw_runs[k].front().position);
    worst_raw_in = std::max(worst_raw_in, (raw_painted - vertex).norm() * kInchesPerUnit);
  }
  // Without the reference, the moves (up to 25 degrees and 2 in) put the paint far off.
  EXPECT_GT(worst_raw_in, 0.5);
}

}  // namespace
}  // namespace scanpaint::tracking
