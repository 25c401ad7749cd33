// Pose sources named in one string: the parts of a spec, each kind's keys and their checks, and the sources
// the specs open (a replay of a log written here, an OpenTrack socket, a Fastrak on the virtual device).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/errors.h"
#include "emulator_rig.h"
#include "support/temp_dir.h"
#include "tracking/dtrack_source.h"
#include "tracking/opentrack_source.h"
#include "tracking/pose_log.h"
#include "tracking/source_spec.h"
#include "tracking/vrpn_source.h"

namespace scanpaint::tracking {
namespace {

using ::testing::HasSubstr;

std::string spec_error(std::string_view text) {
  try {
    open_source(text);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SourceSpec, SplitsKindTargetAndOptions) {
  SourceSpec s = parse_source_spec("fastrak:/dev/ttyUSB0?baud=9600&stations=1,2");
  EXPECT_EQ(s.kind, "fastrak");
  EXPECT_EQ(s.target, "/dev/ttyUSB0");
  ASSERT_EQ(s.options.size(), 2u);
  EXPECT_EQ(s.options[0], (std::pair<std::string, std::string>{"baud", "9600"}));
  EXPECT_EQ(s.options[1], (std::pair<std::string, std::string>{"stations", "1,2"}));
  s = parse_source_spec("opentrack");
  EXPECT_EQ(s.kind, "opentrack");
  EXPECT_EQ(s.target, "");
  EXPECT_TRUE(s.options.empty());
  // The target keeps its own colons (VRPN's Tracker0@host:3883, an address and a port).
  s = parse_source_spec("opentrack:0.0.0.0:4242");
  EXPECT_EQ(s.target, "0.0.0.0:4242");
  s = parse_source_spec("replay:a b.csv?speed=0");
  EXPECT_EQ(s.target, "a b.csv");
  EXPECT_EQ(s.options.at(0).second, "0");
}

TEST(SourceSpec, RefusesWhatItCannotUseNamingTheSpec) {
  EXPECT_THAT(spec_error("polaris:/dev/x"), HasSubstr("source 'polaris:/dev/x': unknown source kind 'polaris' (known: fastrak, opentrack, replay"));
  EXPECT_THAT(spec_error(":4242"), HasSubstr("no source kind"));
  EXPECT_THAT(spec_error("fastrak"), HasSubstr("name the serial port"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?bauds=9600"), HasSubstr("unknown key 'bauds' for fastrak (accepted: baud, stations, units, stylus)"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?baud"), HasSubstr("option 'baud' is not KEY=VALUE"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?baud=1&baud=2"), HasSubstr("key 'baud' given twice"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?stations=1,5"), HasSubstr("station '5' is not a whole number from 1 to 4"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?stations=1,,2"), HasSubstr("station ''"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?units=furlong"), HasSubstr("units 'furlong' not accepted (in, cm)"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?units=mm"), HasSubstr("units 'mm' not accepted (in, cm)"));
  EXPECT_THAT(spec_error("fastrak:/dev/x?baud=7"), HasSubstr("unsupported baud rate 7"));
  EXPECT_THAT(spec_error("opentrack:99999"), HasSubstr("port '99999'"));
  EXPECT_THAT(spec_error("opentrack:4242?pressed=yes"), HasSubstr("pressed 'yes'"));
  EXPECT_THAT(spec_error("replay"), HasSubstr("name the pose log"));
  EXPECT_THAT(spec_error("replay:x.csv?speed=nan"), HasSubstr("speed 'nan' is not a number"));
  EXPECT_THAT(spec_error("replay:x.csv?speed=-1"), HasSubstr("speed '-1'"));
}

TEST(SourceSpec, OpensAReplayThatDeliversTheLogAsWritten) {
  scanpaint::test::TempDir dir;
  std::vector<PoseSample> samples(40);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].t_s = 0.01 * static_cast<double>(i);
    samples[i].position = {static_cast<double>(i), -2.5, 0.125};
    samples[i].station = 1 + static_cast<int>(i % 2);
    samples[i].pressed = i > 10;
    samples[i].force = static_cast<float>(i) / 64.0f;
  }
  write_pose_log(samples, dir / "in.csv");
  auto source = open_source("replay:" + (dir / "in.csv").string() + "?speed=0&units=mm");
  EXPECT_EQ(source->units(), LengthUnit::mm);
  source->start();
  std::vector<PoseSample> got;
  while (got.size() < samples.size()) {
    auto s = source->pop_for(std::chrono::seconds(10));
    ASSERT_TRUE(s.has_value()) << "after " << got.size();
    got.push_back(*s);
  }
  source->stop();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(got[i].position, samples[i].position) << i;
    EXPECT_EQ(got[i].station, samples[i].station) << i;
    EXPECT_EQ(got[i].pressed, samples[i].pressed) << i;
    EXPECT_EQ(got[i].force, samples[i].force) << i;
  }
}

TEST(SourceSpec, OpensOpenTrackOnTheAddressAndPortGiven) {
  auto source = open_source("opentrack:127.0.0.1:0?pressed=1");
  auto* opentrack = dynamic_cast<OpenTrackSource*>(source.get());
  ASSERT_NE(opentrack, nullptr);
  EXPECT_NE(opentrack->port(), 0);
  EXPECT_THAT(source->name(), HasSubstr("127.0.0.1:"));
  EXPECT_EQ(source->units(), LengthUnit::cm);
  // A port already taken is the socket's error, not a crash.
  const std::string taken = "opentrack:127.0.0.1:" + std::to_string(opentrack->port());
  EXPECT_THROW(open_source(taken), IoError);
}

TEST(SourceSpec, OpensVrpnWithItsSensorsAndButton) {
  auto source = open_source("vrpn:Tracker0@tcp://127.0.0.1:3883?stylus=3&object=0&button=Button0&paint=2");
  auto* vrpn = dynamic_cast<VrpnSource*>(source.get());
  ASSERT_NE(vrpn, nullptr);
  EXPECT_EQ(source->units(), LengthUnit::m);
  EXPECT_THAT(source->name(), HasSubstr("Tracker0"));
  EXPECT_THAT(spec_error("vrpn"), HasSubstr("name the tracker"));
  EXPECT_THAT(spec_error("vrpn:Tracker0@localhost?stylus=1&object=1"), HasSubstr("object"));
  EXPECT_THAT(spec_error("vrpn:Tracker0@localhost?paint=300"), HasSubstr("paint '300'"));
  EXPECT_THAT(spec_error("vrpn:Tracker0@localhost?sensor=1"), HasSubstr("unknown key 'sensor' for vrpn"));
}

TEST(SourceSpec, OpensDTrackWhereTold) {
  auto source = open_source("dtrack:127.0.0.1:0?stylus=2&flystick=1&object=1&button=1&force=1");
  auto* dtrack = dynamic_cast<DTrackSource*>(source.get());
  ASSERT_NE(dtrack, nullptr);
  EXPECT_NE(dtrack->port(), 0);
  EXPECT_EQ(dtrack->config().address, "127.0.0.1");
  EXPECT_EQ(dtrack->config().stylus_id, 2);
  EXPECT_EQ(dtrack->config().stylus_kind, DTrackStylusKind::flystick);
  EXPECT_EQ(dtrack->config().object_body_id, 1);
  EXPECT_EQ(dtrack->config().paint_button, 1);
  EXPECT_TRUE(source->has_force());
  EXPECT_EQ(source->units(), LengthUnit::mm);
  EXPECT_THAT(spec_error("dtrack:5000?force=1"), HasSubstr("force controller needs a Flystick"));
  EXPECT_THAT(spec_error("dtrack:5000?button=16"), HasSubstr("button '16'"));
  EXPECT_THAT(spec_error("dtrack:5000?body=1"), HasSubstr("unknown key 'body' for dtrack"));
}

TEST(SourceSpec, OpensAFastrakThatReadsBothStationsOfTheVirtualDevice) {
  VirtualFastrakConfig config;
  config.reference_sensor = true;
  config.baud = 0;
  config.rate_hz = 240;
  test_rig::EmulatorRig rig(test_rig::sphere_world(HandScript{}), config);
  auto source = open_source("fastrak:" + rig.link().string() + "?stations=1,2");
  EXPECT_EQ(source->units(), LengthUnit::in);
  source->start();
  bool station[3] = {false, false, false};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!(station[1] && station[2]) && std::chrono::steady_clock::now() < deadline) {
    if (auto s = source->pop_for(std::chrono::milliseconds(100))) station[s->station == 2 ? 2 : 1] = true;
  }
  source->stop();
  EXPECT_TRUE(station[1]);
  EXPECT_TRUE(station[2]);
}

}  // namespace
}  // namespace scanpaint::tracking
