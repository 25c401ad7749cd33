// The tracker panel's logic against the virtual Fastrak on a real pseudo-terminal. Nothing here asserts on
// time: waits are generous and only bound the test.
#include "app/tracker_session.h"

#include <gtest/gtest.h>

#include <thread>

#include "core/errors.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "tracking/pose_log.h"

namespace scanpaint::app {
namespace {

std::vector<tracking::PoseSample> poll_until(TrackerSession& session, std::size_t count) {
  std::vector<tracking::PoseSample> all;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (all.size() < count && std::chrono::steady_clock::now() < give_up) {
    const auto fresh = session.poll();
    all.insert(all.end(), fresh.begin(), fresh.end());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return all;
}

TEST(TrackerSession, VirtualFastrakDeliversSamplesOnTheObject) {
  const Mesh mesh = test::icosphere(2);
  TrackerSettings settings;
  settings.kind = TrackerKind::virtual_fastrak;
  settings.inches_per_mesh_unit = 3;
  settings.noise_in = 0;
  TrackerSession session;
  session.start(settings, &mesh);
  ASSERT_TRUE(session.running());
  ASSERT_NE(session.virtual_world(), nullptr);
  const auto samples = poll_until(session, 60);
  ASSERT_GE(samples.size(), 60u) << session.status_line();
  EXPECT_EQ(session.units(), LengthUnit::in);
  EXPECT_EQ(session.virtual_inches_per_mesh_unit(), 3.0);
  EXPECT_GT(session.rate_hz(), 0);
  // While the button is held the tip is on the unit sphere (noise off; the record's fixed-point quantization
  // is below a thousandth of an inch).
  const Similarity truth = session.virtual_world()->mesh_from_tracker();
  std::size_t pressed = 0;
  for (const auto& s : samples) {
    if (!s.pressed) continue;
    ++pressed;
    EXPECT_NEAR(truth.apply(s.position).norm(), 1.0, 0.02);
  }
  EXPECT_GT(pressed, 10u);
  EXPECT_NE(session.status_line().find("running"), std::string::npos);
  session.stop();
  EXPECT_FALSE(session.running());
  EXPECT_EQ(session.status_line(), "no tracker");
}

TEST(TrackerSession, TheVirtualFastraksObjectSensorIsStation2) {
  const Mesh mesh = test::icosphere(2);
  TrackerSettings settings;
  settings.kind = TrackerKind::virtual_fastrak;
  settings.inches_per_mesh_unit = 3;
  settings.noise_in = 0;
  settings.reference_sensor = true;
  TrackerSession session;
  session.start(settings, &mesh);
  const auto samples = poll_until(session, 120);
  ASSERT_GE(samples.size(), 120u) << session.status_line();
  // The object does not move in this world: every station-2 sample is its sensor's one pose.
  const tracking::RigidPose sensor = session.virtual_world()->object_sensor(0.0);
  std::size_t stylus = 0, reference = 0;
  for (const auto& s : samples) {
    if (s.station == 1) ++stylus;
    if (s.station != 2) continue;
    ++reference;
    EXPECT_LT((s.position - sensor.position).norm(), 0.01);
    EXPECT_LT(s.orientation.angularDistance(sensor.orientation), 0.01);
  }
  EXPECT_GT(reference, 30u);
  EXPECT_GT(stylus, 30u);
}

TEST(TrackerSession, RecordsToPosesCsv) {
  test::TempDir dir;
  const Mesh mesh = test::icosphere(1);
  TrackerSession session;
  EXPECT_THROW(session.start_recording(dir / "POSES.csv"), InvalidInput);
  TrackerSettings settings;
  settings.inches_per_mesh_unit = 3;
  session.start(settings, &mesh);
  session.start_recording(dir / "POSES.csv");
  const auto samples = poll_until(session, 30);
  ASSERT_GE(samples.size(), 30u);
  EXPECT_FALSE(std::filesystem::exists(dir / "POSES.csv")) << "appears only when committed";
  const std::size_t written = session.stop_recording();
  EXPECT_EQ(written, samples.size());
  const auto back = tracking::read_pose_log(dir / "POSES.csv");
  ASSERT_EQ(back.size(), samples.size());
  EXPECT_NEAR((back.back().position - samples.back().position).norm(), 0, 1e-9);
}

TEST(TrackerSession, BadSettingsLeaveNothingRunning) {
  TrackerSession session;
  TrackerSettings settings;
  EXPECT_THROW(session.start(settings, nullptr), InvalidInput);  // the virtual Fastrak needs a mesh
  EXPECT_FALSE(session.running());
  settings.kind = TrackerKind::replay;
  EXPECT_THROW(session.start(settings, nullptr), InvalidInput);
  settings.replay_path = "/nonexistent/POSES.csv";
  EXPECT_THROW(session.start(settings, nullptr), IoError);
  settings.kind = TrackerKind::opentrack;
  settings.opentrack_port = 70000;
  EXPECT_THROW(session.start(settings, nullptr), InvalidInput);
  settings.opentrack_port = 0;
  settings.opentrack_address = "not an address";
  EXPECT_THROW(session.start(settings, nullptr), InvalidInput);
  settings.kind = TrackerKind::spec;
  settings.source_spec = "polaris:/dev/x";
  EXPECT_THROW(session.start(settings, nullptr), InvalidInput);
  settings.source_spec = "replay";
  EXPECT_THROW(session.start(settings, nullptr), InvalidInput);
  settings.source_spec = "replay:/nonexistent/POSES.csv";
  EXPECT_THROW(session.start(settings, nullptr), IoError);
  EXPECT_FALSE(session.running());
  EXPECT_TRUE(session.poll().empty());
}

TEST(TrackerSession, ReplaysAPoseLog) {
  test::TempDir dir;
  std::vector<tracking::PoseSample> log(20);
  for (std::size_t i = 0; i < log.size(); ++i) {
    log[i].t_s = 0.001 * static_cast<double>(i);
    log[i].position = Vec3d(static_cast<double>(i), 0, 0);
  }
  tracking::write_pose_log(log, dir / "POSES.csv");
  TrackerSession session;
  TrackerSettings settings;
  settings.kind = TrackerKind::replay;
  settings.replay_path = (dir / "POSES.csv").string();
  settings.replay_speed = 0;
  session.start(settings, nullptr);
  const auto samples = poll_until(session, 20);
  ASSERT_EQ(samples.size(), 20u);
  EXPECT_EQ(samples[7].position.x(), 7.0);
}

TEST(TrackerSession, StartsASourceNamedBySpec) {
  test::TempDir dir;
  std::vector<tracking::PoseSample> log(30);
  for (std::size_t i = 0; i < log.size(); ++i) {
    log[i].t_s = 0.001 * static_cast<double>(i);
    log[i].position = Vec3d(static_cast<double>(i), 1, 0);
    log[i].station = 1 + static_cast<int>(i % 2);
  }
  tracking::write_pose_log(log, dir / "POSES.csv");
  TrackerSession session;
  TrackerSettings settings;
  settings.kind = TrackerKind::spec;
  settings.source_spec = "replay:" + (dir / "POSES.csv").string() + "?speed=0&units=mm";
  settings.reference_station = 2;
  session.start(settings, nullptr);
  EXPECT_EQ(session.units(), LengthUnit::mm);
  const auto samples = poll_until(session, 30);
  ASSERT_EQ(samples.size(), 30u);
  EXPECT_EQ(samples[7].position.x(), 7.0);
  EXPECT_EQ(samples[7].station, 2);
  session.stop();
  // Spec sources have the stylus on 1 and the object's sensor on 2.
  settings.stylus_station = 3;
  EXPECT_THROW(session.start(settings, nullptr), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::app

namespace scanpaint::app {
namespace {

TEST(TrackerSettingsInProject, EachSourceRoundTripsThroughTheProjectsSettings) {
  session::TrackerSettings base;
  base.stylus_station = 2;
  base.tip_offset = Eigen::Vector3d(1, 2, 3);
  TrackerSettings s;
  s.kind = TrackerKind::opentrack;
  s.opentrack_address = "10.1.2.3";
  s.opentrack_port = 5000;
  s.replay_speed = 2;
  s.script.kind = tracking::HandScript::Kind::idle;
  s.script.scan_count = 77;
  s.inches_per_mesh_unit = 0.5;
  s.seed = 9;
  s.stylus_station = 3;
  s.reference_station = 4;
  const session::TrackerSettings p = to_project_settings(s, base);
  EXPECT_EQ(p.source, "opentrack");
  EXPECT_EQ(p.device, "10.1.2.3:5000");
  EXPECT_EQ(p.stylus_station, 3);
  EXPECT_EQ(p.reference_station, std::optional<int>(4));
  EXPECT_TRUE(p.tip_offset) << "what the panel does not set comes from the project";
  const TrackerSettings back = from_project_settings(p);
  EXPECT_EQ(back.kind, TrackerKind::opentrack);
  EXPECT_EQ(back.opentrack_address, "10.1.2.3");
  EXPECT_EQ(back.opentrack_port, 5000);
  EXPECT_EQ(back.replay_speed, 2);
  EXPECT_EQ(back.script.kind, tracking::HandScript::Kind::idle);
  EXPECT_EQ(back.script.scan_count, 77u);
  EXPECT_EQ(back.inches_per_mesh_unit, 0.5);
  EXPECT_EQ(back.seed, 9u);
  EXPECT_EQ(back.stylus_station, 3);
  EXPECT_EQ(back.reference_station, std::optional<int>(4));

  for (const TrackerKind kind :
       {TrackerKind::fastrak, TrackerKind::virtual_fastrak, TrackerKind::replay, TrackerKind::spec}) {
    TrackerSettings t;
    t.kind = kind;
    t.serial_port = "/dev/ttyS3";
    t.replay_path = "/data/POSES.csv";
    t.source_spec = "vrpn:Tracker0@lab?object=1";
    const TrackerSettings u = from_project_settings(to_project_settings(t, base));
    EXPECT_EQ(u.kind, kind);
    if (kind == TrackerKind::fastrak) {
      EXPECT_EQ(u.serial_port, "/dev/ttyS3");
    }
    if (kind == TrackerKind::replay) {
      EXPECT_EQ(u.replay_path, "/data/POSES.csv");
    }
    if (kind == TrackerKind::spec) {
      EXPECT_EQ(to_project_settings(t, base).source, "spec");
      EXPECT_EQ(u.source_spec, "vrpn:Tracker0@lab?object=1");
    }
  }
  // A project with no tracker gives the panel's defaults, with the stations it keeps.
  EXPECT_EQ(from_project_settings(session::TrackerSettings{}).kind, TrackerSettings{}.kind);
  session::TrackerSettings none;
  none.stylus_station = 2;
  none.reference_station = 1;
  EXPECT_EQ(from_project_settings(none).stylus_station, 2);
  EXPECT_EQ(from_project_settings(none).reference_station, std::optional<int>(1));
}

// Stations a source cannot give are refused before anything starts, with the reason.
TEST(TrackerSession, StationsTheSourceCannotGiveAreRefused) {
  const Mesh mesh = test::icosphere(1);
  TrackerSession session;
  const auto refused = [&](const TrackerSettings& settings, const std::string& words) {
    try {
      session.start(settings, &mesh);
      ADD_FAILURE() << "started";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
    EXPECT_FALSE(session.running());
  };
  TrackerSettings same;
  same.stylus_station = 2;
  same.reference_station = 2;
  refused(same, "different positive stations");
  TrackerSettings virtual_three;
  virtual_three.reference_station = 3;
  refused(virtual_three, "object sensor on station 2");
  TrackerSettings opentrack;
  opentrack.kind = TrackerKind::opentrack;
  opentrack.opentrack_port = 0;
  opentrack.reference_station = 2;
  refused(opentrack, "one pose");
  TrackerSettings fastrak;
  fastrak.kind = TrackerKind::fastrak;
  fastrak.serial_port = "/nonexistent/tty";
  fastrak.reference_station = 5;
  refused(fastrak, "station");
}

// Reference station 2 gives the virtual Fastrak its object sensor, without reference_sensor set.
TEST(TrackerSession, ReferenceStationTwoGivesTheVirtualFastrakItsObjectSensor) {
  const Mesh mesh = test::icosphere(1);
  TrackerSettings settings;
  settings.inches_per_mesh_unit = 3;
  settings.reference_station = 2;
  TrackerSession session;
  session.start(settings, &mesh);
  const auto samples = poll_until(session, 60);
  std::size_t reference = 0;
  for (const auto& s : samples) reference += s.station == 2;
  EXPECT_GT(reference, 10u) << session.status_line();
}

}  // namespace
}  // namespace scanpaint::app
