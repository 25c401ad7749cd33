// The virtual Fastrak spoken to by hand over its pseudo-terminal: it answers the command set as the device
// would, byte for byte, and its distortion, rate and line limits behave as specified.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <thread>

#include "core/errors.h"
#include "emulator_rig.h"
#include "tracking/serial_port.h"

namespace scanpaint::tracking {
namespace {

using Clock = std::chrono::steady_clock;

// Reads until at least n bytes arrived (or 10 s passed).
std::string read_bytes(SerialPort& port, std::size_t n) {
  std::string out;
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  while (out.size() < n && Clock::now() < give_up) port.read_some(out, std::chrono::milliseconds(50));
  return out;
}

// What arrives within a short quiet period (for "nothing should come").
std::string read_quiet(SerialPort& port, std::chrono::milliseconds quiet) {
  std::string out;
  port.read_some(out, quiet);
  return out;
}

// Reads until a whole status record has arrived, skipping anything before it.
std::string read_status(SerialPort& port) {
  std::string out;
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  std::size_t end = 0;
  while (Clock::now() < give_up) {
    if (fastrak::find_status_record(out, &end)) return out.substr(end - fastrak::kStatusRecordBytes, fastrak::kStatusRecordBytes);
    port.read_some(out, std::chrono::milliseconds(50));
  }
  return out;
}

void send(SerialPort& port, std::string_view text) {
  ASSERT_EQ(port.write_all(text, std::chrono::milliseconds(2000)), SerialPort::Result::ok);
}

VirtualFastrakConfig quiet_device() {
  VirtualFastrakConfig c;
  c.noise_in = 0;
  c.noise_deg = 0;
  return c;
}

TEST(VirtualFastrak, AnswersTheCommandSetByteForByte) {
  test_rig::EmulatorRig rig(test_rig::sphere_world(HandScript{}), quiet_device());
  SerialPort port(rig.link(), 115200);
  send(port, "S");
  const std::string status = read_status(port);
  ASSERT_EQ(status.size(), fastrak::kStatusRecordBytes);
  EXPECT_EQ(status.substr(0, 6), "21S000");  // ASCII, inches, continuous off
  EXPECT_EQ(status.substr(status.size() - 2), "\r\n");

  // Power-up output: the default 47-byte record, the hand's idle pose in inches.
  send(port, "P");
  const std::string ascii = read_bytes(port, 47);
  ASSERT_EQ(ascii.size(), 47u);
  const auto record = fastrak::decode_record(ascii, fastrak::default_output_list(), fastrak::Format::ascii);
  ASSERT_TRUE(record);
  const HandState idle = rig.device().world().hand(-1);
  EXPECT_LT((*record->position - idle.tip).cwiseAbs().maxCoeff(), 0.0051);
  EXPECT_LT(fastrak::record_orientation(*record)->angularDistance(idle.orientation), 2e-4);

  // Binary, centimetres, a new list, back to back with no line endings between immediate commands.
  send(port, "fuO1,2,11,16,1\rS");
  const std::string status2 = read_status(port);
  EXPECT_EQ(status2.substr(0, 6), "21S003");
  send(port, "P");
  const std::string binary = read_bytes(port, 35);
  const auto r2 = fastrak::decode_record(binary, fastrak::driver_output_list(), fastrak::Format::binary);
  ASSERT_TRUE(r2);
  EXPECT_LT((*r2->position - 2.54 * idle.tip).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_FALSE(*r2->stylus_pressed);

  // No sensor at station 2: turning it on is refused and nothing more is sent.
  send(port, "l2,1\r\nP");
  EXPECT_EQ(read_bytes(port, 35).size(), 35u);
  EXPECT_EQ(read_quiet(port, std::chrono::milliseconds(100)), "");
  EXPECT_EQ(rig.device().stats().rejected_commands, 1u);

  // Continuous output, then off again; W restores the factory state.
  send(port, "C");
  EXPECT_GE(read_bytes(port, 35 * 5).size(), 35u * 5);
  send(port, "c\r\nW\r\nS");
  EXPECT_EQ(read_status(port).substr(0, 6), "21S000");

  // Ctrl-Y: the device reinitializes and ignores commands for a while.
  send(port, std::string(1, fastrak::kReinitialize) + "S");
  EXPECT_EQ(read_quiet(port, std::chrono::milliseconds(100)), "");
}

TEST(VirtualFastrak, TipOffsetCommandMovesTheReportedPoint) {
  VirtualFastrakConfig config = quiet_device();
  config.stylus_tip_offset_in = Eigen::Vector3d(4, 0, 0);
  test_rig::EmulatorRig rig(test_rig::sphere_world(HandScript{}), config);
  SerialPort port(rig.link(), 115200);
  const HandState idle = rig.device().world().hand(-1);
  send(port, "P");
  auto factory = fastrak::decode_record(read_bytes(port, 47), fastrak::default_output_list(), fastrak::Format::ascii);
  ASSERT_TRUE(factory);
  EXPECT_LT((*factory->position - idle.tip).cwiseAbs().maxCoeff(), 0.0051);  // factory offset = the stylus's
  send(port, "N1,0,0,0\rP");
  auto sensor = fastrak::decode_record(read_bytes(port, 47), fastrak::default_output_list(), fastrak::Format::ascii);
  ASSERT_TRUE(sensor);
  const Eigen::Vector3d expected = idle.tip - idle.orientation * Eigen::Vector3d(4, 0, 0);
  EXPECT_LT((*sensor->position - expected).cwiseAbs().maxCoeff(), 0.0051);
}

TEST(VirtualFastrak, DistortionPushesAwayFromItsCentre) {
  const auto world = test_rig::sphere_world(HandScript{});
  const Eigen::Vector3d tip = world->hand(0).tip;  // idle: the stylus sensor is at the tip (no offset)
  const Eigen::Vector3d from_centre = Eigen::Vector3d(1, 2, -2).normalized() * 1.5;
  VirtualFastrakConfig config = quiet_device();
  FieldDistortion d;
  d.centre_in = tip - from_centre;
  d.radius_in = 3;
  d.strength_in = 0.4;
  d.twist_deg = 0;
  config.distortion = d;
  test_rig::EmulatorRig rig(world, config);
  SerialPort port(rig.link(), 115200);
  send(port, "fO1,2,11,1\rP");
  ASSERT_EQ(read_bytes(port, 33).size(), 33u);
  rig.device().stop();  // so that the device has reported the record it wrote
  const auto emissions = rig.emissions();
  ASSERT_EQ(emissions.size(), 1u);
  const Eigen::Vector3d expected = 0.4 * std::exp(-1.5 * 1.5 / (2 * 9.0)) * from_centre.normalized();
  EXPECT_LT((emissions[0].reported_position_in - emissions[0].true_position_in - expected).norm(), 1e-9);
}

TEST(VirtualFastrak, NeverExceedsItsRateOrItsLine) {
  HandScript idle;
  VirtualFastrakConfig config = quiet_device();
  config.rate_hz = 1000;
  config.baud = 115200;  // 56-byte ASCII records need 4.9 ms each: far slower than 1 kHz
  test_rig::EmulatorRig rig(test_rig::sphere_world(idle), config);
  SerialPort port(rig.link(), 115200);
  send(port, "O1,2,11,16,1\rC");
  std::string got = read_bytes(port, 56 * 40);
  const auto stats = rig.device().stats();
  const double elapsed = rig.device().script_time_s();  // after the counts: the bounds below stay bounds
  send(port, "c");
  EXPECT_GE(got.size(), 56u * 40);
  EXPECT_GT(stats.records_dropped, 0u);
  // Upper bounds hold however slow the machine is: the line carries at most one record per 4.86 ms.
  EXPECT_LE(static_cast<double>(stats.records_sent), elapsed / (56 * 10.0 / 115200) + 2);
  EXPECT_LE(static_cast<double>(stats.cycles), elapsed * 1000 + 2);
}

TEST(VirtualFastrak, SharesItsRateAmongStations) {
  VirtualFastrakConfig config = quiet_device();
  config.rate_hz = 120;
  config.baud = 0;
  config.reference_sensor = true;
  test_rig::EmulatorRig rig(test_rig::sphere_world(HandScript{}), config);
  SerialPort port(rig.link(), 115200);
  send(port, "C");
  read_bytes(port, 47 * 20);
  rig.device().stop();
  const auto emissions = rig.emissions();
  const double elapsed = rig.device().script_time_s();  // after the last record: the bound below stays one
  std::size_t station1 = 0;
  for (const auto& e : emissions) station1 += e.station == 1 ? 1 : 0;
  EXPECT_GE(emissions.size(), 20u);
  EXPECT_NEAR(static_cast<double>(station1), static_cast<double>(emissions.size()) / 2, 1.0);
  // Two stations: 60 records a second each, never more.
  EXPECT_LE(static_cast<double>(station1), elapsed * 60 + 2);
}

TEST(VirtualFastrak, RefusesToReplaceAFileAndRemovesItsLink) {
  scanpaint::test::TempDir dir;
  VirtualFastrakConfig config;
  config.link = dir / "port";
  { std::ofstream(dir / "port") << "not a link"; }
  VirtualFastrak blocked(test_rig::sphere_world(HandScript{}), config);
  EXPECT_THROW(blocked.start(), IoError);
  std::filesystem::remove(dir / "port");
  {
    VirtualFastrak device(test_rig::sphere_world(HandScript{}), config);
    device.start();
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "port"));
    EXPECT_EQ(std::filesystem::read_symlink(dir / "port"), device.slave_path());
  }
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(dir / "port")));
}

TEST(VirtualFastrak, FaultPlanParsing) {
  const FaultPlan p = parse_fault_plan("garbage=0.1,drop=0.2,truncate=0.3,error=0.4,disconnect=2.5:0.5,reset=7");
  EXPECT_EQ(p.garbage_probability, 0.1);
  EXPECT_EQ(p.drop_probability, 0.2);
  EXPECT_EQ(p.truncate_probability, 0.3);
  EXPECT_EQ(p.error_probability, 0.4);
  EXPECT_EQ(*p.disconnect_at_s, 2.5);
  EXPECT_EQ(p.disconnect_for_s, 0.5);
  EXPECT_EQ(*p.reset_at_s, 7.0);
  EXPECT_THROW(parse_fault_plan("garbage=2"), InvalidInput);
  EXPECT_THROW(parse_fault_plan("sparks=1"), InvalidInput);
  EXPECT_THROW(parse_fault_plan("drop"), InvalidInput);
  EXPECT_THROW(parse_fault_plan("disconnect=1:0"), InvalidInput);
}

TEST(VirtualWorld, ScriptsTouchTheSurfaceAndStrokesParse) {
  HandScript scan;
  scan.kind = HandScript::Kind::scan;
  scan.scan_count = 200;
  const auto world = test_rig::sphere_world(scan);
  for (std::size_t k = 0; k < scan.scan_count; ++k) {
    const HandState h = world->hand((static_cast<double>(k) + 0.5) * scan.scan_point_s);
    EXPECT_TRUE(h.pressed);
    const Eigen::Vector3d on_mesh = world->mesh_from_tracker().apply(h.tip);
    EXPECT_NEAR(on_mesh.norm(), 1.0, 0.02);  // on the unit ball (to its faceting)
  }
  EXPECT_FALSE(world->hand(world->script_duration_s() + 0.1).pressed);

  const auto strokes = parse_strokes_csv("stroke,x,y,z\n1,0,0,1\n1,0,0.1,1\n\n2,1,0,0\n2,1,0.1,0\n", "s.csv");
  ASSERT_EQ(strokes.size(), 2u);
  EXPECT_EQ(strokes[1][1], Eigen::Vector3d(1, 0.1, 0));
  auto error_of = [](std::string_view text) {
    try {
      parse_strokes_csv(text, "s.csv");
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("(none)");
  };
  EXPECT_NE(error_of("x,y,z\n").find("s.csv: line 1"), std::string::npos);
  EXPECT_NE(error_of("stroke,x,y,z\n1,0,0\n").find("line 2"), std::string::npos);
  EXPECT_NE(error_of("stroke,x,y,z\n1,0,0,1\n2,0,0,1\n2,1,0,1\n").find("single point"), std::string::npos);
  EXPECT_NE(error_of("stroke,x,y,z\n1,0,0,1\n1,0,0,2\n2,0,0,1\n2,1,0,1\n1,5,5,5\n1,5,5,6\n").find("line 6"),
            std::string::npos);
  HandScript pairs;
  pairs.kind = HandScript::Kind::pairs;
  pairs.pair_vertices = {100000};
  EXPECT_THROW(test_rig::sphere_world(pairs), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::tracking
