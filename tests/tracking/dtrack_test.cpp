// ART DTrack: the decoder against frames written by hand from ../shared/specs/dtrack.md (the spec's own
// worked example among them), the encoder against hand-written lines, and the receiver on loopback, first
// with hand-sent datagrams, then against the DTrack emulator playing the virtual world's script, where every
// sample is checked against the world itself.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <mutex>
#include <random>

#include "core/errors.h"
#include "emulator_rig.h"
#include "io/mesh_io.h"
#include "support/run.h"
#include "tracking/dtrack_emulator.h"
#include "tracking/dtrack_protocol.h"
#include "tracking/dtrack_source.h"

namespace scanpaint::tracking {
namespace {

using test_rig::eventually;

// The spec's worked example, CR LF after every line.
const std::string kSpecExample =
    "fr 1234\r\n"
    "ts2 1700000000 250000 3500\r\n"
    "6dcal 3\r\n"
    "6d 1 [0 0.987][100.000 -250.500 1200.000][0.000000 1.000000 0.000000 -1.000000 0.000000 0.000000 0.000000 "
    "0.000000 1.000000]\r\n"
    "6df2 1 1 [0 1.000 6 2][10.000 20.000 30.000][1.000000 0.000000 0.000000 0.000000 1.000000 0.000000 0.000000 "
    "0.000000 1.000000][33 -0.500 1.000]\r\n"
    "3d 2 [7 1.000][1.000 2.000 3.000] [9 1.000][4.000 5.000 6.000]\r\n";

dtrack::Frame decoded(std::string_view datagram) {
  auto r = dtrack::decode_frame(datagram);
  EXPECT_TRUE(r.ok()) << r.error.message;
  return r.frame.value_or(dtrack::Frame{});
}

std::string error_of(std::string_view datagram) {
  const auto r = dtrack::decode_frame(datagram);
  return r.ok() ? std::string("(decoded)") : r.error.message;
}

TEST(DTrackProtocol, DecodesTheSpecsWorkedExample) {
  const dtrack::Frame f = decoded(kSpecExample);
  EXPECT_EQ(f.frame, 1234u);
  EXPECT_EQ(*f.epoch_s, 1700000000);
  EXPECT_EQ(*f.epoch_us, 250000u);
  EXPECT_EQ(*f.latency_us, 3500u);
  EXPECT_DOUBLE_EQ(*f.time_of_day_s, 80000.25);  // as the SDK derives it
  EXPECT_EQ(*f.calibrated_bodies, 3u);
  ASSERT_EQ(f.bodies.size(), 1u);
  EXPECT_EQ(f.bodies[0].id, 0);
  EXPECT_EQ(f.bodies[0].quality, 0.987);
  EXPECT_EQ(f.bodies[0].position_mm, Eigen::Vector3d(100, -250.5, 1200));
  // Column-wise: (0 1 0) is the first column, so the body's +X points along the room's +Y: 90 deg about +Z.
  Eigen::Matrix3d r;
  r << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_EQ(f.bodies[0].rotation, r);
  const auto q = dtrack::rotation_to_quaternion(f.bodies[0].rotation);
  ASSERT_TRUE(q);
  EXPECT_NEAR(std::abs(q->w()), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(q->z() * (q->w() > 0 ? 1 : -1), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(q->x(), 0, 1e-12);
  EXPECT_NEAR(q->y(), 0, 1e-12);
  ASSERT_EQ(f.flysticks.size(), 1u);
  const dtrack::Flystick& fs = f.flysticks[0];
  EXPECT_EQ(*f.flystick_format, dtrack::FlystickFormat::new_6df2);
  EXPECT_TRUE(fs.tracked());
  EXPECT_EQ(fs.button_count, 6);
  EXPECT_EQ(fs.buttons, 33u);
  EXPECT_TRUE(fs.pressed(0));
  EXPECT_TRUE(fs.pressed(5));
  for (int b : {1, 2, 3, 4, 6, -1}) EXPECT_FALSE(fs.pressed(b)) << b;
  ASSERT_EQ(fs.controllers.size(), 2u);
  EXPECT_EQ(fs.controllers[0], -0.5);
  EXPECT_EQ(fs.controllers[1], 1.0);
  EXPECT_EQ(fs.position_mm, Eigen::Vector3d(10, 20, 30));
  EXPECT_EQ(fs.rotation, Eigen::Matrix3d::Identity());
  EXPECT_EQ(f.skipped_lines, 1u);  // the 3d line
}

TEST(DTrackProtocol, OldFlystickFormatHasEightButtonsAndTheHatAsJoystick) {
  // The spec's old-format equivalent: three extra angles in the position block, ignored.
  const dtrack::Frame f = decoded("fr 1\r\n6df 1 [0 1.000 33][10.0 20.0 30.0 0.0 0.0 0.0][1 0 0 0 1 0 0 0 1]\r\n");
  ASSERT_EQ(f.flysticks.size(), 1u);
  EXPECT_EQ(*f.flystick_format, dtrack::FlystickFormat::old_6df);
  const dtrack::Flystick& fs = f.flysticks[0];
  EXPECT_EQ(fs.button_count, 8);
  EXPECT_TRUE(fs.pressed(0));
  EXPECT_TRUE(fs.pressed(5));
  EXPECT_EQ(fs.controllers, (std::vector<double>{-1.0, 0.0}));  // 0x20: x = -1
  EXPECT_EQ(fs.position_mm, Eigen::Vector3d(10, 20, 30));
  // 0x80 x = +1, 0x10 y = -1, 0x40 y = +1.
  EXPECT_EQ(decoded("fr 1\n6df 1 [0 1 128][0 0 0][1 0 0 0 1 0 0 0 1]").flysticks[0].controllers, (std::vector<double>{1, 0}));
  EXPECT_EQ(decoded("fr 1\n6df 1 [0 1 16][0 0 0][1 0 0 0 1 0 0 0 1]").flysticks[0].controllers, (std::vector<double>{0, -1}));
  EXPECT_EQ(decoded("fr 1\n6df 1 [0 1 64][0 0 0][1 0 0 0 1 0 0 0 1]").flysticks[0].controllers, (std::vector<double>{0, 1}));
  // Both formats in one frame: the new one is kept.
  const dtrack::Frame both = decoded("fr 1\n6df 1 [0 1 1][0 0 0][1 0 0 0 1 0 0 0 1]\n6df2 1 1 [0 1 6 2][5 5 5][1 0 0 0 1 0 0 0 1][2 0 0]\n");
  EXPECT_EQ(*both.flystick_format, dtrack::FlystickFormat::new_6df2);
  EXPECT_EQ(both.flysticks[0].buttons, 2u);
}

TEST(DTrackProtocol, LineEndsUnknownLinesExtraNumbersAndUntrackedFlysticks) {
  const std::string body = "6d 1 [3 0.5][1 2 3 10 20 30][1 0 0 0 1 0 0 0 1]";
  // LF, CR, CR LF, runs of them, and no end on the last line.
  for (const std::string eol : {"\n", "\r", "\r\n", "\r\n\r\n", "\n\n\n"}) {
    const dtrack::Frame f = decoded("fr 9" + eol + "ts 12.500000" + eol + "glcal 2" + eol + body + eol + "xyz [1 2]");
    EXPECT_EQ(f.frame, 9u);
    EXPECT_EQ(*f.time_of_day_s, 12.5);
    ASSERT_EQ(f.bodies.size(), 1u) << "line end " << eol.size();
    EXPECT_EQ(f.bodies[0].position_mm, Eigen::Vector3d(1, 2, 3));
    EXPECT_EQ(f.skipped_lines, 2u);
    EXPECT_EQ(f.body(3), &f.bodies[0]);
    EXPECT_EQ(f.body(0), nullptr);
  }
  // A NUL after a line break ends the datagram, whatever follows.
  EXPECT_EQ(decoded(std::string("fr 2\r\n\0garbage[[[", 17)).bodies.size(), 0u);
  // `6d 0`, and a frame with only its counter.
  EXPECT_TRUE(decoded("fr 3\r\n6d 0\r\n").bodies.empty());
  EXPECT_FALSE(decoded("fr 4").time_of_day_s);
  // Untracked Flysticks: quality -1, zeros; the buttons stay valid.
  const dtrack::Frame u = decoded(
      "fr 5\r\n6df2 2 2 [0 -1.000 6 2][0.000 0.000 0.000][0 0 0 0 0 0 0 0 0][1 0.000 0.000] "
      "[1 1.000 6 2][1.000 2.000 3.000][0 -1 0 1 0 0 0 0 1][0 0.250 -0.750]\r\n");
  ASSERT_EQ(u.flysticks.size(), 2u);
  EXPECT_FALSE(u.flysticks[0].tracked());
  EXPECT_TRUE(u.flysticks[0].pressed(0));
  EXPECT_FALSE(dtrack::rotation_to_quaternion(u.flysticks[0].rotation));  // the zero matrix is refused
  EXPECT_TRUE(u.flysticks[1].tracked());
  EXPECT_EQ(u.flysticks[1].controllers, (std::vector<double>{0.25, -0.75}));
  EXPECT_EQ(u.flystick(1), &u.flysticks[1]);
  // No buttons and no controllers: an empty fourth block.
  EXPECT_EQ(decoded("fr 6\n6df2 1 1 [0 1 0 0][0 0 0][1 0 0 0 1 0 0 0 1][]").flysticks[0].button_count, 0);
}

TEST(DTrackProtocol, BadInputNamesTheLineAndTheItem) {
  const std::string id = "[1 0 0 0 1 0 0 0 1]";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no frame counter"},
      {"\r\n\r\n", "no frame counter"},
      {"6d 0\r\n", "line 1 (6d): the first line must be the frame counter 'fr'"},
      {"fr\r\n", "line 1 (fr): missing frame counter"},
      {"fr x\r\n", "line 1 (fr): frame counter: 'x' is not an integer"},
      {"fr -1\r\n", "not an integer"},
      {"fr 4294967296\r\n", "line 1 (fr): frame counter: '4294967296' is out of range"},
      {"fr 1 2\r\n", "text after the frame counter"},
      {"fr 1\r\nfr 2\r\n", "line 2 (fr): a second frame counter"},
      {"fr 1\r\nts -1.0\r\n", "line 2 (ts): timestamp"},
      {"fr 1\r\nts 1\r\nts 2\r\n", "line 3 (ts): a second timestamp"},
      {"fr 1\r\nts2 1 1000000 0\r\n", "line 2 (ts2): microseconds 1000000"},
      {"fr 1\r\nts2 1 5\r\n", "line 2 (ts2): missing latency"},
      {"fr 1\r\n6d 2 [0 1.0][1 2 3]" + id + "\r\n", "line 2 (6d): body 2 of 2: [id qu] block missing (the line ends)"},
      {"fr 1\n\n6d 1 [0 1.0][1 2 3][1 0 0 0 1 0 0]\n", "line 3 (6d): body 1 of 1: rotation block has 7 numbers, needs 9"},
      {"fr 1\r\n6d 1 [0 1.0][1 2]" + id, "line 2 (6d): body 1 of 1: position block has 2 numbers, needs 3"},
      {"fr 1\r\n6d 1 [0][1 2 3]" + id, "[id qu] block has 1 number, needs 2"},
      {"fr 1\r\n6d 1 [0 1.0][1 2 3][1 0 0 0 1 0 0 0 1", "rotation block not closed (the line ends)"},
      {"fr 1\r\n6d 1 [0 1.0][1 2 3 [1 0 0 0 1 0 0 0 1]", "position block not closed before the next '['"},
      {"fr 1\r\n6d 1 [0 1.0][1 nan 3]" + id, "body 1 of 1: y: 'nan' is not finite"},
      {"fr 1\r\n6d 1 [0 1.0][1 2 inf]" + id, "'inf' is not finite"},
      {"fr 1\r\n6d 1 [0 1.0][1 2,5 3]" + id, "y: '2,5' is not a number"},
      {"fr 1\r\n6d 1 [0 1.0][1 2 3 x]" + id, "extra value 4: 'x' is not a number"},
      {"fr 1\r\n6d 1 [-2 1.0][1 2 3]" + id, "body 1 of 1: id: '-2' is negative"},
      {"fr 1\r\n6d 1 [0 1.0] 7 [1 2 3]" + id, "position block missing (found '7')"},
      {"fr 1\r\n6d 0 [0 1.0][1 2 3]" + id, "text after the last of the 0 bodies announced"},
      {"fr 1\r\n6d 4000000000 [0 1.0][1 2 3]" + id, "body 2 of 4000000000: [id qu] block missing"},
      {"fr 1\r\n6d 0\r\n6d 0\r\n", "line 3 (6d): a second 6d line"},
      {"fr 1\r\n6df2 1 2\r\n", "line 2 (6df2): Flystick count 2 is more than the 1 defined"},
      {"fr 1\r\n6df2 1 1 [0 1 17 0][0 0 0]" + id + "[0]", "Flystick 1 of 1: 17 buttons, at most 16"},
      {"fr 1\r\n6df2 1 1 [0 1 6 9][0 0 0]" + id + "[0]", "9 controllers, at most 8"},
      {"fr 1\r\n6df2 1 1 [0 1 6 2][0 0 0]" + id + "[64 0 0]", "button bits 64 name buttons beyond its 6"},
      {"fr 1\r\n6df2 1 1 [0 1 6 2][0 0 0]" + id + "[1 0 1.5]", "controller 1 is 1.500000, outside -1..1"},
      {"fr 1\r\n6df2 1 1 [0 1 6 2][0 0 0]" + id + "[1 0]", "buttons and controllers block has 2 numbers, needs 3"},
      {"fr 1\r\n6df2 1 1 [0 1 6 2][0 0 0]" + id, "buttons and controllers block missing"},
      {"fr 1\r\n6df2 2 2 [1 1 6 2][0 0 0]" + id + "[1 0 0]", "Flystick 1 of 2: id 1 out of order (expected 0)"},
      {"fr 1\r\n6df 1 [0 1 1.5][0 0 0]" + id, "line 2 (6df): Flystick 1 of 1: buttons: '1.5' is not an integer"},
      {std::string("fr 1\r\n6d 1 [0 1.0][1 2\0 3]", 26) + id, "y: '2\\x00' is not a number"},
      {std::string(dtrack::kMaxDatagramBytes + 1, ' '), "datagram of 32769 bytes, more than a DTrack frame's 32768"},
  };
  for (const auto& [datagram, expected] : cases) {
    const std::string message = error_of(datagram);
    EXPECT_NE(message.find(expected), std::string::npos) << "input: " << datagram.substr(0, 80) << "\nmessage: " << message;
  }
  // The line number of the error, on its own.
  EXPECT_EQ(dtrack::decode_frame("fr 1\r\nts 1\r\n6d x\r\n").error.line, 3u);
  EXPECT_EQ(dtrack::decode_frame("fr 1\r6d x\r").error.line, 2u);
}

TEST(DTrackProtocol, EncoderWritesWhatTheSpecShows) {
  dtrack::Frame f;
  f.frame = 1234;
  f.time_of_day_s = 80000.25;
  f.epoch_s = 1700000000;
  f.epoch_us = 250000;
  f.latency_us = 3500;
  f.calibrated_bodies = 3;
  Eigen::Matrix3d r;
  r << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  f.bodies.push_back({0, 0.987, Eigen::Vector3d(100, -250.5, 1200), r});
  dtrack::Flystick fs;
  fs.id = 0;
  fs.quality = 1;
  fs.position_mm = Eigen::Vector3d(10, 20, 30);
  fs.button_count = 6;
  fs.buttons = 33;
  fs.controllers = {-0.5, 1.0};
  f.flysticks.push_back(fs);
  f.flystick_format = dtrack::FlystickFormat::new_6df2;
  dtrack::EncodeOptions ts2;
  ts2.use_ts2 = true;
  // The spec's example without its 3d line, byte for byte.
  EXPECT_EQ(dtrack::encode_frame(f, ts2), kSpecExample.substr(0, kSpecExample.find("3d 2")));
  dtrack::EncodeOptions lf;
  lf.line_end = "\n";
  f.flystick_format = dtrack::FlystickFormat::old_6df;
  f.bodies.clear();
  EXPECT_EQ(dtrack::encode_frame(f, lf),
            "fr 1234\nts 80000.250000\n6dcal 3\n6d 0\n"
            "6df 1 [0 1.000 33][10.000 20.000 30.000][1.000000 0.000000 0.000000 0.000000 1.000000 0.000000 0.000000 "
            "0.000000 1.000000]\n");
  f.flysticks[0].id = 1;
  EXPECT_THROW(dtrack::encode_frame(f), InvalidInput);
  f.flysticks[0].id = 0;
  f.flysticks[0].position_mm.x() = std::nan("");
  EXPECT_THROW(dtrack::encode_frame(f), InvalidInput);
}

TEST(DTrackProtocol, RandomFramesSurviveEncodingToThePrintedPrecision) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mm(-3000, 3000), unit(-1, 1), q01(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    dtrack::Frame f;
    f.frame = static_cast<std::uint32_t>(rng());
    f.time_of_day_s = std::floor(q01(rng) * 86400e6) / 1e6;
    const int bodies = static_cast<int>(rng() % 4);
    for (int b = 0; b < bodies; ++b) {
      const Eigen::Quaterniond q = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
      f.bodies.push_back({b * 2, q01(rng), Eigen::Vector3d(mm(rng), mm(rng), mm(rng)), q.toRotationMatrix()});
    }
    const int sticks = static_cast<int>(rng() % 3);
    for (int s = 0; s < sticks; ++s) {
      dtrack::Flystick fs;
      fs.id = s;
      fs.quality = q01(rng);
      fs.position_mm = Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
      fs.rotation = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized().toRotationMatrix();
      fs.button_count = static_cast<int>(rng() % 17);
      fs.buttons = static_cast<std::uint32_t>(rng()) & ((1u << fs.button_count) - 1u);
      fs.controllers.resize(rng() % 9);
      for (double& c : fs.controllers) c = unit(rng);
      f.flysticks.push_back(fs);
    }
    if (sticks > 0) f.flystick_format = dtrack::FlystickFormat::new_6df2;
    const dtrack::Frame back = decoded(dtrack::encode_frame(f));
    EXPECT_EQ(back.frame, f.frame);
    EXPECT_NEAR(*back.time_of_day_s, *f.time_of_day_s, 1e-9);
    ASSERT_EQ(back.bodies.size(), f.bodies.size());
    for (std::size_t i = 0; i < f.bodies.size(); ++i) {
      EXPECT_EQ(back.bodies[i].id, f.bodies[i].id);
      EXPECT_NEAR(back.bodies[i].quality, f.bodies[i].quality, 0.0005 + 1e-12);
      EXPECT_LE((back.bodies[i].position_mm - f.bodies[i].position_mm).cwiseAbs().maxCoeff(), 0.0005 + 1e-9);
      EXPECT_LE((back.bodies[i].rotation - f.bodies[i].rotation).cwiseAbs().maxCoeff(), 5e-7 + 1e-12);
    }
    ASSERT_EQ(back.flysticks.size(), f.flysticks.size());
    for (std::size_t i = 0; i < f.flysticks.size(); ++i) {
      EXPECT_EQ(back.flysticks[i].buttons, f.flysticks[i].buttons);
      EXPECT_EQ(back.flysticks[i].button_count, f.flysticks[i].button_count);
      ASSERT_EQ(back.flysticks[i].controllers.size(), f.flysticks[i].controllers.size());
      for (std::size_t c = 0; c < f.flysticks[i].controllers.size(); ++c) {
        EXPECT_NEAR(back.flysticks[i].controllers[c], f.flysticks[i].controllers[c], 0.0005 + 1e-12);
      }
    }
  }
}

// The spec's quaternion formula (trace > 0 branch), written out as a second implementation.
Eigen::Quaterniond spec_quaternion(const Eigen::Matrix3d& r) {
  const double b[9] = {r(0, 0), r(1, 0), r(2, 0), r(0, 1), r(1, 1), r(2, 1), r(0, 2), r(1, 2), r(2, 2)};
  const double t = b[0] + b[4] + b[8];
  const double w = 0.5 * std::sqrt(1 + t);
  return Eigen::Quaterniond(w, (b[5] - b[7]) / (4 * w), (b[6] - b[2]) / (4 * w), (b[1] - b[3]) / (4 * w));
}

TEST(DTrackProtocol, RotationToQuaternionAgreesWithTheSpecsFormula) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1, 1);
  int checked = 0;
  while (checked < 100) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
    const Eigen::Matrix3d r = q.toRotationMatrix();
    if (r.trace() <= 0.1) continue;
    const auto got = dtrack::rotation_to_quaternion(r);
    ASSERT_TRUE(got);
    EXPECT_LT(got->angularDistance(spec_quaternion(r)), 1e-9);
    ++checked;
  }
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1;
  EXPECT_FALSE(dtrack::rotation_to_quaternion(reflection));
  EXPECT_FALSE(dtrack::rotation_to_quaternion(2 * Eigen::Matrix3d::Identity()));
  Eigen::Matrix3d with_nan = Eigen::Matrix3d::Identity();
  with_nan(1, 2) = std::nan("");
  EXPECT_FALSE(dtrack::rotation_to_quaternion(with_nan));
}

TEST(DTrackSamples, RolesStationsButtonsAndForce) {
  const dtrack::Frame f = decoded(kSpecExample);
  DTrackConfig body;
  body.stylus_id = 0;
  body.pressed = true;
  auto s = samples_from_dtrack_frame(f, body);
  ASSERT_TRUE(s.stylus);
  EXPECT_FALSE(s.object);
  EXPECT_EQ(s.stylus->station, kDTrackStylusStation);
  EXPECT_EQ(s.stylus->position, Eigen::Vector3d(100, -250.5, 1200));  // millimetres, as sent
  EXPECT_TRUE(stylus_direction(*s.stylus).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(s.stylus->pressed);
  EXPECT_EQ(s.stylus->force, 0.0f);

  DTrackConfig stick;
  stick.stylus_kind = DTrackStylusKind::flystick;
  stick.stylus_id = 0;
  stick.object_body_id = 0;  // a Flystick and a body may share an id: they are numbered separately
  stick.force_controller = 1;
  s = samples_from_dtrack_frame(f, stick);
  ASSERT_TRUE(s.stylus && s.object);
  EXPECT_EQ(s.stylus->position, Eigen::Vector3d(10, 20, 30));
  EXPECT_TRUE(s.stylus->pressed);       // button 0 of 33
  EXPECT_EQ(s.stylus->force, 1.0f);     // controller 1 = 1.0
  EXPECT_EQ(s.object->station, kDTrackObjectStation);
  EXPECT_EQ(s.object->position, Eigen::Vector3d(100, -250.5, 1200));
  stick.paint_button = 1;
  stick.force_controller = 0;  // -0.5: below the rest position, no force
  s = samples_from_dtrack_frame(f, stick);
  EXPECT_FALSE(s.stylus->pressed);
  EXPECT_EQ(s.stylus->force, 0.0f);
  stick.paint_button = 5;
  EXPECT_TRUE(samples_from_dtrack_frame(f, stick).stylus->pressed);

  // Absent or untracked: no sample for that role. A tracked body whose matrix is not a rotation: an error.
  DTrackConfig other;
  other.stylus_id = 4;
  other.object_body_id = 0;
  s = samples_from_dtrack_frame(f, other);
  EXPECT_FALSE(s.stylus);
  EXPECT_TRUE(s.object);
  const dtrack::Frame untracked = decoded("fr 1\n6df2 1 1 [0 -1.000 6 2][0 0 0][0 0 0 0 0 0 0 0 0][1 0 0]\n");
  EXPECT_FALSE(samples_from_dtrack_frame(untracked, stick).stylus);
  EXPECT_TRUE(samples_from_dtrack_frame(untracked, stick).error.empty());
  const dtrack::Frame sheared = decoded("fr 1\n6d 1 [0 1.000][0 0 0][1 0 0 0.5 1 0 0 0 1]\n");
  s = samples_from_dtrack_frame(sheared, body);
  EXPECT_FALSE(s.stylus);
  EXPECT_NE(s.error.find("not a rotation"), std::string::npos);

  DTrackConfig bad;
  bad.object_body_id = 0;
  EXPECT_THROW(DTrackSource{bad}, InvalidInput);  // stylus body 0 and object body 0
  bad = DTrackConfig{};
  bad.force_controller = 0;
  EXPECT_THROW(DTrackSource{bad}, InvalidInput);  // force needs a Flystick
  bad = DTrackConfig{};
  bad.paint_button = 16;
  EXPECT_THROW(DTrackSource{bad}, InvalidInput);
  bad = DTrackConfig{};
  bad.address = "localhost";
  EXPECT_THROW(DTrackSource{bad}, InvalidInput);
}

class DTrackTestSender {
 public:
  explicit DTrackTestSender(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    addr_.sin_family = AF_INET;
    addr_.sin_port = htons(port);
    ::inet_pton(AF_INET, "127.0.0.1", &addr_.sin_addr);
  }
  ~DTrackTestSender() { ::close(fd_); }
  void send(std::string_view bytes) {
    ASSERT_EQ(::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&addr_), sizeof addr_),
              static_cast<ssize_t>(bytes.size()));
  }

 private:
  int fd_ = -1;
  sockaddr_in addr_{};
};

DTrackConfig loopback_config() {
  DTrackConfig c;
  c.address = "127.0.0.1";
  c.port = 0;
  return c;
}

std::string body_frame(std::uint32_t fr, std::optional<double> ts, double x_mm) {
  std::string out = "fr " + std::to_string(fr) + "\r\n";
  if (ts) {
    char line[64];
    std::snprintf(line, sizeof line, "ts %.6f\r\n", *ts);
    out += line;
  }
  return out + "6d 1 [0 1.000][" + std::to_string(x_mm) + " 0 0][1 0 0 0 1 0 0 0 1]\r\n";
}

TEST(DTrackSource, HandSentDatagramsNewestWinsCountsAndMidnight) {
  DTrackConfig config = loopback_config();
  EXPECT_EQ(DTrackConfig{}.address, "0.0.0.0");  // the default: every interface
  EXPECT_EQ(DTrackConfig{}.port, 5000);
  DTrackSource source(config);
  ASSERT_NE(source.port(), 0);
  EXPECT_EQ(source.units(), LengthUnit::mm);
  DTrackTestSender sender(source.port());
  // Waiting before the thread reads: frames 10, 11, 13 (12 lost), garbage, a truncated frame; only 13 is used.
  sender.send(body_frame(10, 86399.9, 1));
  sender.send(body_frame(11, 86399.95, 2));
  sender.send(body_frame(13, 86399.975, 3));
  sender.send("\x01\x02garbage\xff");
  const std::string whole = body_frame(14, 0.01, 4);
  sender.send(whole.substr(0, whole.size() - 12));
  sender.send(std::string(dtrack::kMaxDatagramBytes + 10, 'x'));
  source.start();
  auto first = source.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(first);
  EXPECT_EQ(first->position, Eigen::Vector3d(3, 0, 0));
  EXPECT_EQ(first->station, 1);
  EXPECT_DOUBLE_EQ(first->t_s, 86399.975);  // DTrack's clock
  EXPECT_TRUE(eventually([&] { return source.counters().malformed == 3; }));
  DTrackStats stats = source.stats();
  EXPECT_EQ(stats.frames, 3u);
  EXPECT_EQ(stats.frames_superseded, 2u);
  EXPECT_EQ(stats.frames_missing, 1u);
  EXPECT_NE(stats.last_error.find("more than a DTrack frame's"), std::string::npos);

  // After midnight the clock continues past 86400.
  sender.send(body_frame(15, 0.025, 5));
  auto second = source.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(second);
  EXPECT_EQ(second->position, Eigen::Vector3d(5, 0, 0));
  EXPECT_NEAR(second->t_s, 86400.025, 1e-9);
  EXPECT_NEAR(second->t_s - first->t_s, 0.05, 1e-9);

  // A datagram from before midnight arriving late keeps its day; the counter going back is counted.
  sender.send(body_frame(14, 86399.99, 4));
  auto late = source.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(late);
  EXPECT_NEAR(late->t_s, 86399.99, 1e-9);
  EXPECT_EQ(source.stats().counter_restarts, 1u);
  // The counter restarting (DTrack restarted) is counted, not fatal; the clock is still after midnight.
  sender.send(body_frame(2, 0.5, 6));
  auto restarted = source.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(restarted);
  EXPECT_NEAR(restarted->t_s, 86400.5, 1e-9);
  EXPECT_EQ(source.stats().counter_restarts, 2u);
  // No timestamp: stamped with the host's seconds since start.
  sender.send(body_frame(3, std::nullopt, 7));
  auto untimed = source.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(untimed);
  EXPECT_LT(untimed->t_s, 1000.0);
  EXPECT_EQ(source.status(), SourceStatus::running);
  source.stop();
  EXPECT_EQ(source.status(), SourceStatus::stopped);
}

// ---- against the emulator ----------------------------------------------------------------------------------

// One stroke over the 6-inch ball (3 in per unit), quick: about 1.2 s of script.
HandScript one_stroke() {
  HandScript script;
  script.kind = HandScript::Kind::strokes;
  script.stroke_speed_in_s = 6;
  script.approach_s = 0.25;
  script.lift_s = 0.2;
  std::vector<Eigen::Vector3d> arc;
  for (int i = 0; i < 12; ++i) {
    const double a = 0.1 * i;
    arc.emplace_back(0.8 * std::cos(a), 0.8 * std::sin(a), 0.6);
  }
  script.strokes.push_back(arc);
  return script;
}

constexpr double kStartOfDay = 86399.5;  // the emulators' frame 0: half a second before midnight

class EmulatorRun {
 public:
  EmulatorRun(std::shared_ptr<const VirtualWorld> world, DTrackEmulatorConfig emulator, DTrackConfig receiver)
      : world_(world) {
    receiver.address = "127.0.0.1";
    receiver.port = 0;
    source_ = std::make_unique<DTrackSource>(receiver);
    source_->set_status_callback([this](SourceStatus status, std::string_view) {
      std::lock_guard lock(mutex_);
      statuses_.push_back(status);
    });
    emulator.host = "127.0.0.1";
    emulator.port = source_->port();
    emulator.start_time_of_day_s = kStartOfDay;
    emulator_ = std::make_unique<DTrackEmulator>(world, emulator);
    emulator_->set_emission_callback([this](const DTrackEmission& e) {
      std::lock_guard lock(mutex_);
      emissions_.emplace(e.frame, e);
    });
    source_->start();
    emulator_->start();
  }
  ~EmulatorRun() {
    emulator_->stop();
    source_->stop();
  }

  //! Samples until one from script time `until_s` or later has arrived (or 20 s passed).
  std::vector<PoseSample> collect_until(double until_s) {
    return test_rig::collect(
        *source_, [&](const std::vector<PoseSample>& s) { return !s.empty() && script_time(s.back()) >= until_s; },
        std::chrono::seconds(20));
  }
  static double script_time(const PoseSample& s) { return s.t_s - kStartOfDay; }
  //! Stops the emulator and waits until the receiver has taken in every datagram it sent (decoded or refused).
  void finish() {
    emulator_->stop();
    const auto sent = emulator_->stats();
    eventually([&] { return source_->stats().frames + source_->counters().malformed >= sent.frames_sent + sent.garbage_sent; },
               std::chrono::seconds(10));
  }
  DTrackSource& source() { return *source_; }
  DTrackEmulator& emulator() { return *emulator_; }
  std::map<std::uint32_t, DTrackEmission> emissions() {
    std::lock_guard lock(mutex_);
    return emissions_;
  }
  std::vector<SourceStatus> statuses() {
    std::lock_guard lock(mutex_);
    return statuses_;
  }

 private:
  std::shared_ptr<const VirtualWorld> world_;
  std::unique_ptr<DTrackSource> source_;
  std::unique_ptr<DTrackEmulator> emulator_;
  std::mutex mutex_;
  std::map<std::uint32_t, DTrackEmission> emissions_;
  std::vector<SourceStatus> statuses_;
};

struct Checked {
  std::size_t stylus = 0, object = 0, pressed = 0;
  double worst_mm = 0, worst_rad = 0;
};

// Every sample against the virtual world itself at its frame's script time (k / rate, from DTrack's clock):
// the stylus tip and rotation, the button, the force, the object's body. Positions are compared in inches
// after the source's own unit conversion, so they are the numbers the virtual Fastrak reports as truth.
// A `6d` stylus has no button: pass its configured constant as `constant_pressed`.
Checked check_against_world(const std::vector<PoseSample>& samples, const VirtualWorld& world, double rate_hz,
                            LengthUnit units, bool with_force, std::optional<bool> constant_pressed = std::nullopt) {
  Checked c;
  const double to_inches = *metres_per_unit(units) / *metres_per_unit(LengthUnit::in);
  EXPECT_DOUBLE_EQ(to_inches * 25.4, 1.0);
  for (const PoseSample& s : samples) {
    const double k = std::round(EmulatorRun::script_time(s) * rate_hz);
    const double t = k / rate_hz;
    EXPECT_NEAR(EmulatorRun::script_time(s), t, 1e-6);  // on a frame's time, to the printed microsecond
    const Eigen::Vector3d inches = s.position * to_inches;
    if (s.station == kDTrackStylusStation) {
      const HandState hand = world.hand(t);
      const double mm = (inches - hand.tip).cwiseAbs().maxCoeff() * 25.4;
      const double rad = s.orientation.angularDistance(hand.orientation);
      c.worst_mm = std::max(c.worst_mm, mm);
      c.worst_rad = std::max(c.worst_rad, rad);
      EXPECT_LE(mm, 0.0005 + 1e-9) << "t " << t;  // 3 decimals of millimetres
      EXPECT_LE(rad, 2e-5) << "t " << t;          // 6 decimals of matrix entries
      EXPECT_EQ(s.pressed, constant_pressed.value_or(hand.pressed)) << "t " << t;
      if (with_force) {
        EXPECT_NEAR(s.force, dtrack_emulated_force(t, hand.pressed), 0.0005 + 1e-6) << "t " << t;
      }
      ++c.stylus;
      c.pressed += s.pressed ? 1 : 0;
    } else {
      EXPECT_EQ(s.station, kDTrackObjectStation);
      const RigidPose object = world.object_sensor(t);
      EXPECT_LE((inches - object.position).cwiseAbs().maxCoeff() * 25.4, 0.0005 + 1e-9) << "t " << t;
      EXPECT_LE(s.orientation.angularDistance(object.orientation), 2e-5) << "t " << t;
      ++c.object;
    }
  }
  return c;
}

TEST(DTrackEmulator, BodyStylusAndObjectBodyArriveAsTheWorldScriptsThem) {
  WorldOptions options;
  options.move_object = true;  // the object's body must follow the object
  options.move_interval_s = 0.4;
  const auto world = test_rig::sphere_world(one_stroke(), options);
  DTrackEmulatorConfig emulator;
  emulator.rate_hz = 120;
  emulator.stylus_id = 2;
  emulator.object_body_id = 0;
  emulator.first_frame = 4000000000u;
  DTrackConfig receiver;
  receiver.stylus_id = 2;
  receiver.object_body_id = 0;
  receiver.pressed = true;
  EmulatorRun run(world, emulator, receiver);
  const auto samples = run.collect_until(world->script_duration_s());
  run.finish();
  ASSERT_FALSE(samples.empty());
  EXPECT_EQ(run.source().units(), LengthUnit::mm);
  const Checked c = check_against_world(samples, *world, 120, run.source().units(), false, true);
  EXPECT_GT(c.stylus, 20u);
  EXPECT_GT(c.object, 20u);
  // Both roles of a frame share its time; time runs on across midnight.
  std::size_t pairs = 0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    EXPECT_GE(samples[i].t_s, samples[i - 1].t_s);
    // Within a frame the object comes first, so that the stylus is anchored to its own frame's object.
    if (samples[i].t_s == samples[i - 1].t_s) {
      EXPECT_EQ(samples[i - 1].station, kDTrackObjectStation);
      EXPECT_EQ(samples[i].station, kDTrackStylusStation);
      ++pairs;
    }
  }
  EXPECT_GT(pairs, 20u);
  EXPECT_GT(samples.back().t_s, 86400.0);
  const DTrackStats stats = run.source().stats();
  EXPECT_EQ(run.source().counters().malformed, 0u);
  EXPECT_GT(stats.skipped_lines, 0u);  // the emulator's 3d and unknown lines
  EXPECT_EQ(stats.stylus_not_tracked, 0u);
  // Every frame sent was decoded or is a counter gap (the host fell behind): nothing else is lost.
  const auto sent = run.emulator().stats();
  EXPECT_EQ(stats.frames, sent.frames_sent);
  EXPECT_EQ(stats.frames_missing, sent.frames_skipped);
}

TEST(DTrackEmulator, FlystickButtonsForceAndALostStylus) {
  const auto world = test_rig::sphere_world(one_stroke());
  DTrackEmulatorConfig emulator;
  emulator.rate_hz = 100;
  emulator.stylus_kind = DTrackStylusKind::flystick;
  emulator.stylus_id = 1;  // Flystick 0 is listed untracked before it
  emulator.paint_button = 7;  // beyond a Flystick2's 6 buttons: the emulator lists 8
  emulator.object_body_id = 3;
  emulator.use_ts2 = true;
  emulator.line_end = "\n";
  emulator.faults.lose_stylus_at_s = 0.5;
  emulator.faults.lose_stylus_for_s = 0.3;
  DTrackConfig receiver;
  receiver.stylus_kind = DTrackStylusKind::flystick;
  receiver.stylus_id = 1;
  receiver.paint_button = 7;
  receiver.force_controller = 1;
  receiver.object_body_id = 3;
  EmulatorRun run(world, emulator, receiver);
  const auto samples = run.collect_until(world->script_duration_s());
  run.finish();
  const Checked c = check_against_world(samples, *world, 100, run.source().units(), true);
  EXPECT_GT(c.stylus, 20u);
  EXPECT_GT(c.pressed, 5u);
  EXPECT_GT(c.object, 20u);
  // While the stylus was lost: object samples, no stylus samples.
  std::size_t object_while_lost = 0;
  for (const auto& s : samples) {
    const double t = EmulatorRun::script_time(s);
    if (t >= 0.5 + 1e-6 && t < 0.8 - 1e-6) {
      EXPECT_EQ(s.station, kDTrackObjectStation) << "t " << t;
      ++object_while_lost;
    }
  }
  EXPECT_GT(object_while_lost, 5u);
  EXPECT_GT(run.source().stats().stylus_not_tracked, 5u);
  EXPECT_EQ(run.source().estimated_device_latency(), std::chrono::microseconds(3500));  // ts2's latency
  EXPECT_EQ(run.source().counters().malformed, 0u);
}

TEST(DTrackEmulator, OldFlystickFormatGivesTheButton) {
  const auto world = test_rig::sphere_world(one_stroke());
  DTrackEmulatorConfig emulator;
  emulator.rate_hz = 100;
  emulator.stylus_kind = DTrackStylusKind::flystick;
  emulator.flystick_format = dtrack::FlystickFormat::old_6df;
  emulator.extra_lines = false;
  DTrackConfig receiver;
  receiver.stylus_kind = DTrackStylusKind::flystick;
  EmulatorRun run(world, emulator, receiver);
  const auto samples = run.collect_until(world->script_duration_s());
  run.finish();
  const Checked c = check_against_world(samples, *world, 100, run.source().units(), false);
  EXPECT_GT(c.pressed, 5u);
  EXPECT_LT(c.pressed, c.stylus);
  for (const auto& s : samples) EXPECT_EQ(s.force, 0.0f);
}

TEST(DTrackEmulator, GarbageAndTruncatedDatagramsAreCountedNotFatal) {
  const auto world = test_rig::sphere_world(one_stroke());
  DTrackEmulatorConfig emulator;
  emulator.rate_hz = 120;
  emulator.stylus_kind = DTrackStylusKind::flystick;
  emulator.object_body_id = 1;
  emulator.faults = parse_dtrack_fault_plan("garbage=0.25,truncate=0.25");
  DTrackConfig receiver;
  receiver.stylus_kind = DTrackStylusKind::flystick;
  receiver.object_body_id = 1;
  receiver.force_controller = 1;
  EmulatorRun run(world, emulator, receiver);
  const auto samples = run.collect_until(world->script_duration_s());
  run.finish();
  const auto sent = run.emulator().stats();
  const auto counters = run.source().counters();
  EXPECT_GT(sent.garbage_sent, 10u);
  EXPECT_GT(sent.truncated, 10u);
  // Every garbage datagram is refused; a truncated one is refused unless it was cut between whole lines.
  EXPECT_GE(counters.malformed, sent.garbage_sent);
  EXPECT_LE(counters.malformed, sent.garbage_sent + sent.truncated);
  EXPECT_GT(counters.malformed, sent.garbage_sent);
  EXPECT_FALSE(run.source().stats().last_error.empty());
  // What did arrive is still exactly the world's.
  const Checked c = check_against_world(samples, *world, 120, run.source().units(), true);
  EXPECT_GT(c.stylus, 20u);
  for (SourceStatus s : run.statuses()) EXPECT_NE(s, SourceStatus::failed);
}

TEST(DTrackEmulator, APausedSenderStallsTheSourceWhichRecovers) {
  HandScript idle;
  const auto world = test_rig::sphere_world(idle);
  DTrackEmulatorConfig emulator;
  emulator.rate_hz = 60;
  emulator.faults = parse_dtrack_fault_plan("pause=0.3:0.9");
  DTrackConfig receiver;
  receiver.silence_timeout = std::chrono::milliseconds(300);
  EmulatorRun run(world, emulator, receiver);
  const auto samples = run.collect_until(1.5);
  run.finish();
  const std::vector<SourceStatus> statuses = run.statuses();
  const auto stalled = std::find(statuses.begin(), statuses.end(), SourceStatus::stalled);
  ASSERT_NE(stalled, statuses.end());
  EXPECT_NE(std::find(stalled, statuses.end(), SourceStatus::running), statuses.end());
  EXPECT_EQ(run.source().status(), SourceStatus::running);
  EXPECT_EQ(run.source().counters().resyncs, 1u);
  for (const auto& s : samples) {
    const double t = EmulatorRun::script_time(s);
    EXPECT_FALSE(t > 0.3 + 1e-6 && t < 1.2 - 1e-6) << "a sample from the pause, t " << t;
  }
  // The paused frames are counter gaps.
  const auto sent = run.emulator().stats();
  EXPECT_GE(sent.frames_paused, 50u);
  EXPECT_EQ(run.source().stats().frames_missing, sent.frames_paused + sent.frames_skipped);
  check_against_world(samples, *world, 60, run.source().units(), false);
}

// `scanpaint emulate dtrack` as a user runs it, received here: the tips of a scan (button held on the
// surface), mapped through the truth file it wrote (room millimetres -> mesh), lie on the ball.
TEST(DTrackEmulator, TheEmulateCommandSendsAScanThatItsTruthPutsOnTheMesh) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(2), dir / "ball.ply");
  DTrackConfig receiver = loopback_config();
  receiver.stylus_kind = DTrackStylusKind::flystick;
  receiver.stylus_id = 1;
  receiver.object_body_id = 3;
  receiver.force_controller = 1;
  receiver.queue_capacity = 1024;
  DTrackSource source(receiver);
  source.start();
  const auto result = scanpaint::test::run(
      {scanpaint::test::cli_path(), "emulate", "dtrack", "--object", (dir / "ball.ply").string(), "--mesh-units", "in",
       "--to", "127.0.0.1:" + std::to_string(source.port()), "--flystick", "1", "--object-body", "3", "--scan", "100",
       "--rate", "100", "--noise-mm", "0", "--noise-deg", "0", "--truth", (dir / "truth.json").string(), "--exit-when-done"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("frames sent"), std::string::npos) << result.err;
  const nlohmann::json truth = nlohmann::json::parse(std::ifstream(dir / "truth.json"));
  EXPECT_EQ(truth.at("tracker_units"), "mm");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = truth.at("mesh_from_tracker").at(static_cast<std::size_t>(r)).at(static_cast<std::size_t>(c));
  // The emulator has exited: its datagrams are all in the socket or read already.
  eventually([&] { return source.stats().frames >= 100; }, std::chrono::seconds(5));
  std::vector<PoseSample> samples;
  source.drain(samples);
  source.stop();
  std::size_t on_surface = 0, objects = 0;
  for (const auto& s : samples) {
    if (s.station == kDTrackObjectStation) {
      ++objects;
      continue;
    }
    if (!s.pressed) continue;
    const Eigen::Vector3d on_mesh = (m * s.position.homogeneous()).head<3>();
    EXPECT_NEAR(on_mesh.norm(), 1.0, 0.02);  // on the unit ball, to its faceting
    EXPECT_GT(s.force, 0.1f);                 // the emulated trigger's analog value while pressed
    ++on_surface;
  }
  EXPECT_GT(on_surface, 50u);
  EXPECT_GT(objects, 50u);
}

TEST(DTrackEmulator, FaultPlanParsing) {
  const DTrackFaultPlan p = parse_dtrack_fault_plan("garbage=0.1,truncate=0.2,lose=1.5:0.5,lose-object=2,pause=3:4");
  EXPECT_EQ(p.garbage_probability, 0.1);
  EXPECT_EQ(p.truncate_probability, 0.2);
  EXPECT_EQ(*p.lose_stylus_at_s, 1.5);
  EXPECT_EQ(p.lose_stylus_for_s, 0.5);
  EXPECT_EQ(*p.lose_object_at_s, 2.0);
  EXPECT_EQ(p.lose_object_for_s, 1.0);
  EXPECT_EQ(*p.pause_at_s, 3.0);
  EXPECT_EQ(p.pause_for_s, 4.0);
  EXPECT_THROW(parse_dtrack_fault_plan("garbage=2"), InvalidInput);
  EXPECT_THROW(parse_dtrack_fault_plan("drop=0.1"), InvalidInput);
  EXPECT_THROW(parse_dtrack_fault_plan("pause"), InvalidInput);
  EXPECT_THROW(parse_dtrack_fault_plan("pause=1:0"), InvalidInput);
  EXPECT_THROW(parse_dtrack_fault_plan("lose=x"), InvalidInput);
  const auto world = test_rig::sphere_world(HandScript{});
  DTrackEmulatorConfig bad;
  bad.rate_hz = 0;
  EXPECT_THROW(DTrackEmulator(world, bad), InvalidInput);
  bad = DTrackEmulatorConfig{};
  bad.object_body_id = 0;  // the body stylus is 0 too
  EXPECT_THROW(DTrackEmulator(world, bad), InvalidInput);
  bad = DTrackEmulatorConfig{};
  bad.host = "no such host.invalid";
  EXPECT_THROW(DTrackEmulator(world, bad), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::tracking
