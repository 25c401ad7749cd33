// VRPN: the decoder against bytes written by hand from ../shared/specs/vrpn.md, device names, and the client
// against the emulator over real TCP on loopback (direct and UDP lob), with its faults; the samples are held
// to the virtual world's script, the truth the Fastrak emulator plays too.

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/errors.h"
#include "emulator_rig.h"
#include "io/mesh_io.h"
#include "support/run.h"
#include "tracking/vrpn_emulator.h"
#include "tracking/vrpn_protocol.h"
#include "tracking/vrpn_source.h"

extern char** environ;

namespace scanpaint::tracking {
namespace {

using ::testing::HasSubstr;
using test_rig::eventually;

std::string hex(std::string_view text) {
  std::string out;
  int nibble = -1;
  for (char c : text) {
    int v = -1;
    if (c >= '0' && c <= '9') v = c - '0';
    if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
    if (v < 0) continue;
    if (nibble < 0) {
      nibble = v;
    } else {
      out += static_cast<char>(nibble * 16 + v);
      nibble = -1;
    }
  }
  return out;
}

// From the spec's worked example.
const std::string kCookieHex = "76 72 70 6e 3a 20 76 65 72 2e 20 30 37 2e 33 38 20 20 30 00 00 00 00 00";
const std::string kSenderTracker0Hex =
    "00 00 00 25 65 00 00 00 00 00 00 00 00 00 00 01  ff ff ff ff 00 00 00 00"
    "00 00 00 09 54 72 61 63 6b 65 72 30 00 00 00 00";
const std::string kPosQuatHex =
    "00 00 00 58 65 00 00 00 00 07 a1 20 00 00 00 01"
    "00 00 00 04 00 00 00 07 00 00 00 00 00 00 00 00"
    "3f f0 00 00 00 00 00 00 40 00 00 00 00 00 00 00"
    "3f e0 00 00 00 00 00 00 00 00 00 00 00 00 00 00"
    "00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00"
    "3f f0 00 00 00 00 00 00";
const std::string kButtonChangeHex =
    "00 00 00 20 65 00 00 00 00 00 00 00 00 00 00 01"
    "00 00 00 05 00 00 00 00 00 00 00 02 00 00 00 01";
// Written by hand from the layout: type 4 = "vrpn_Tracker Pos_Quat" (21 characters, L = 22, length 50, 6
// padding bytes); type 5 = "vrpn_Button Change" (18 characters, L = 19, length 47, 1 padding byte).
const std::string kTypePosQuatHex =
    "00 00 00 32 65 00 00 00 00 00 00 00 00 00 00 04 ff ff ff fe 00 00 00 00"
    "00 00 00 16 76 72 70 6e 5f 54 72 61 63 6b 65 72 20 50 6f 73 5f 51 75 61 74 00"
    "00 00 00 00 00 00";
const std::string kTypeButtonChangeHex =
    "00 00 00 2f 65 00 00 00 00 00 00 00 00 00 00 05 ff ff ff fe 00 00 00 00"
    "00 00 00 13 76 72 70 6e 5f 42 75 74 74 6f 6e 20 43 68 61 6e 67 65 00"
    "00";

std::vector<vrpn::Event> decode_all(std::string_view bytes, vrpn::StreamDecoder& decoder) {
  std::vector<vrpn::Event> events;
  decoder.feed(bytes, events);
  return events;
}

TEST(VrpnProtocol, TheCookieIsTheSpecsBytesAndMajorVersionsAreChecked) {
  EXPECT_EQ(vrpn::encode_cookie(), hex(kCookieHex));
  EXPECT_TRUE(vrpn::check_cookie(hex(kCookieHex)).ok);
  EXPECT_TRUE(vrpn::check_cookie(hex(kCookieHex)).message.empty());
  std::string minor = vrpn::encode_cookie();
  minor[15] = '5';  // 07.35
  EXPECT_TRUE(vrpn::check_cookie(minor).ok);
  EXPECT_THAT(vrpn::check_cookie(minor).message, HasSubstr("07.35"));
  std::string major = vrpn::encode_cookie();
  major[12] = '8';  // 08.38
  EXPECT_FALSE(vrpn::check_cookie(major).ok);
  EXPECT_THAT(vrpn::check_cookie(major).message, HasSubstr("08.38"));
  std::string log = vrpn::encode_cookie();
  log[18] = '4';
  EXPECT_FALSE(vrpn::check_cookie(log).ok);
  EXPECT_FALSE(vrpn::check_cookie(vrpn::encode_cookie().substr(0, 23)).ok);

  vrpn::StreamDecoder decoder;
  EXPECT_TRUE(decode_all(major + hex(kSenderTracker0Hex), decoder).empty());
  ASSERT_TRUE(decoder.error().has_value());
  EXPECT_THAT(*decoder.error(), HasSubstr("08.38"));
}

TEST(VrpnProtocol, EncodersWriteTheWorkedExample) {
  const vrpn::TimeValue t{0x65000000, 0};
  std::string out;
  vrpn::encode_description(out, vrpn::system_type::sender_description, 1, "Tracker0", t);
  EXPECT_EQ(out, hex(kSenderTracker0Hex));
  out.clear();
  vrpn::encode_description(out, vrpn::system_type::type_description, 4, vrpn::type_name::pos_quat, t);
  EXPECT_EQ(out, hex(kTypePosQuatHex));
  out.clear();
  vrpn::PosQuat report;
  report.sensor = 0;
  report.position = {1.0, 2.0, 0.5};
  vrpn::encode_message(out, {0x65000000, 500000}, 1, 4, vrpn::pos_quat_payload(report), 7);
  EXPECT_EQ(out, hex(kPosQuatHex));
  out.clear();
  vrpn::encode_message(out, t, 1, 5, vrpn::button_change_payload(2, true));
  EXPECT_EQ(out, hex(kButtonChangeHex));
  EXPECT_THROW(vrpn::encode_description(out, -1, 0, std::string(96, 'a'), t), InvalidInput);
  EXPECT_THROW(vrpn::encode_description(out, -1, 0, "", t), InvalidInput);
}

TEST(VrpnProtocol, DecodesTheWorkedExampleByName) {
  const std::string stream = hex(kCookieHex) + hex(kSenderTracker0Hex) + hex(kTypePosQuatHex) + hex(kPosQuatHex) +
                             hex(kTypeButtonChangeHex) + hex(kButtonChangeHex);
  vrpn::StreamDecoder decoder;
  const auto events = decode_all(stream, decoder);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, vrpn::Event::Kind::pos_quat);
  EXPECT_EQ(events[0].sender, "Tracker0");
  EXPECT_EQ(events[0].type, "vrpn_Tracker Pos_Quat");
  EXPECT_EQ(events[0].time, (vrpn::TimeValue{0x65000000, 500000}));
  EXPECT_EQ(events[0].time.total_microseconds(), 0x65000000LL * 1000000 + 500000);
  EXPECT_EQ(events[0].pose.sensor, 0);
  EXPECT_EQ(events[0].pose.position, Eigen::Vector3d(1.0, 2.0, 0.5));
  EXPECT_EQ(events[0].pose.orientation.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_EQ(events[1].kind, vrpn::Event::Kind::button_change);
  EXPECT_EQ(events[1].button.button, 2);
  EXPECT_TRUE(events[1].button.pressed);
  EXPECT_EQ(decoder.counters().messages, 5u);
  EXPECT_EQ(decoder.counters().bytes_discarded, 0u);
  EXPECT_EQ(decoder.counters().resyncs, 0u);
  EXPECT_EQ(decoder.buffered(), 0u);

  // The same bytes one at a time.
  vrpn::StreamDecoder bytewise;
  std::vector<vrpn::Event> pieced;
  for (char c : stream) bytewise.feed(std::string_view(&c, 1), pieced);
  ASSERT_EQ(pieced.size(), 2u);
  EXPECT_EQ(pieced[0].pose.position, events[0].pose.position);
  EXPECT_EQ(pieced[1].button.button, 2);
}

TEST(VrpnProtocol, PayloadsAreCheckedToTheByte) {
  vrpn::PosQuat r;
  r.sensor = 3;
  r.position = {0.1, -0.2, 0.3};
  r.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  const std::string p = vrpn::pos_quat_payload(r);
  ASSERT_EQ(p.size(), 64u);
  ASSERT_TRUE(vrpn::decode_pos_quat(p));
  EXPECT_EQ(vrpn::decode_pos_quat(p)->position, r.position);
  EXPECT_FALSE(vrpn::decode_pos_quat(p.substr(0, 63)));
  EXPECT_FALSE(vrpn::decode_pos_quat(p + '\0'));
  std::string nan = p;
  nan.replace(8, 8, hex("7f f8 00 00 00 00 00 00"));
  EXPECT_FALSE(vrpn::decode_pos_quat(nan));
  vrpn::PosQuat zero = r;
  zero.orientation.coeffs().setZero();
  EXPECT_FALSE(vrpn::decode_pos_quat(vrpn::pos_quat_payload(zero)));  // a sensor out of sight
  vrpn::PosQuat negative = r;
  negative.sensor = -1;
  EXPECT_FALSE(vrpn::decode_pos_quat(vrpn::pos_quat_payload(negative)));

  EXPECT_FALSE(vrpn::decode_button_change(hex("00 00 00 02 00 00 00 02")));  // state 2
  EXPECT_FALSE(vrpn::decode_button_change(hex("00 00 00 02 00 00 00")));
  EXPECT_EQ(vrpn::decode_button_states(hex("00 00 00 02 00 00 00 00 00 00 00 01")), (std::vector<bool>{false, true}));
  EXPECT_FALSE(vrpn::decode_button_states(hex("00 00 00 03 00 00 00 00 00 00 00 01")));  // n says 3, 2 given
  EXPECT_FALSE(vrpn::decode_button_states(hex("00 00 01 01")));                          // n = 257
  EXPECT_FALSE(vrpn::decode_button_states(hex("ff ff ff ff")));                          // n = -1
  EXPECT_EQ(vrpn::decode_description(hex("00 00 00 03 41 42 00")), std::optional<std::string>("AB"));
  EXPECT_FALSE(vrpn::decode_description(hex("00 00 00 04 41 42 00")));  // L past the end
  EXPECT_FALSE(vrpn::decode_description(hex("00 00 00 03 41 42 43")));  // no NUL
  EXPECT_FALSE(vrpn::decode_description(hex("00 00 00 03 41 00 00")));  // NUL inside
  EXPECT_FALSE(vrpn::decode_description(hex("ff ff ff fd 41 42 00")));  // negative L
  EXPECT_EQ(vrpn::decode_text(vrpn::text_payload(1, "careful")), std::optional<std::string>("careful"));
  EXPECT_FALSE(vrpn::decode_text(hex("00 00 00 01 00 00 00 00 41")));  // no NUL
}

// A stream as a server sends it: cookie, descriptions, then n reports.
struct ScriptedStream {
  std::string bytes;
  std::vector<vrpn::PosQuat> reports;
  std::vector<std::size_t> ends;  // end offset of each report
};

ScriptedStream scripted_stream(int n) {
  ScriptedStream s;
  const vrpn::TimeValue t{1700000000, 0};
  s.bytes = vrpn::encode_cookie();
  vrpn::encode_description(s.bytes, -1, 0, "VRPN Control", t);
  vrpn::encode_description(s.bytes, -1, 1, "Tracker0", t);
  vrpn::encode_description(s.bytes, -2, 0, vrpn::type_name::pos_quat, t);
  vrpn::encode_description(s.bytes, -2, 1, vrpn::type_name::velocity, t);
  for (int i = 0; i < n; ++i) {
    vrpn::PosQuat r;
    r.sensor = i % 2;
    r.position = {0.01 * i, -0.5 + 0.003 * i, 1.25};
    r.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.4 + 0.01 * i, Eigen::Vector3d(1, 2, 3).normalized()));
    vrpn::encode_message(s.bytes, {1700000000 + i / 100, (i % 100) * 10000}, 1, 0, vrpn::pos_quat_payload(r), static_cast<std::uint32_t>(i));
    s.reports.push_back(r);
    s.ends.push_back(s.bytes.size());
  }
  return s;
}

// Every decoded report must be one of those sent, exactly (no pose made of garbage).
void expect_all_genuine(const std::vector<vrpn::Event>& events, const std::vector<vrpn::PosQuat>& sent, std::size_t* found = nullptr) {
  std::size_t n = 0;
  for (const auto& e : events) {
    if (e.kind != vrpn::Event::Kind::pos_quat) continue;
    ++n;
    const auto match = std::find_if(sent.begin(), sent.end(), [&](const vrpn::PosQuat& r) {
      return r.sensor == e.pose.sensor && (r.position - e.pose.position).norm() < 1e-12 &&
             (r.orientation.coeffs() - e.pose.orientation.coeffs()).norm() < 1e-12;
    });
    EXPECT_NE(match, sent.end()) << "decoded a report nobody sent: sensor " << e.pose.sensor << " at "
                                 << e.pose.position.transpose();
  }
  if (found) *found = n;
}

TEST(VrpnProtocol, GarbageBetweenMessagesIsSkippedAndCounted) {
  const ScriptedStream clean = scripted_stream(40);
  const std::string garbage = hex("de ad be ef 00 00 00 19 13 37 ff 00 42 7f");
  std::string stream = clean.bytes.substr(0, clean.ends[9]);
  for (int k = 10; k < 40; k += 10) {
    stream += garbage;
    stream += clean.bytes.substr(clean.ends[static_cast<std::size_t>(k - 1)], clean.ends[static_cast<std::size_t>(k + 9)] - clean.ends[static_cast<std::size_t>(k - 1)]);
  }
  vrpn::StreamDecoder decoder;
  const auto events = decode_all(stream, decoder);
  std::size_t found = 0;
  expect_all_genuine(events, clean.reports, &found);
  EXPECT_EQ(found, 40u);  // every report before and after each burst
  EXPECT_EQ(decoder.counters().resyncs, 3u);
  EXPECT_EQ(decoder.counters().bytes_discarded, 3 * garbage.size());
  EXPECT_TRUE(decoder.synchronized());
  EXPECT_FALSE(decoder.error());
}

TEST(VrpnProtocol, ATruncatedMessageCostsAtMostTheNextAndInventsNothing) {
  const ScriptedStream clean = scripted_stream(12);
  const std::size_t start = clean.ends[4];  // report 5 is cut short
  const std::size_t length = clean.ends[5] - start;
  for (std::size_t keep = 1; keep < length; ++keep) {
    const std::string stream = clean.bytes.substr(0, start + keep) + clean.bytes.substr(clean.ends[5]);
    vrpn::StreamDecoder decoder;
    const auto events = decode_all(stream, decoder);
    std::size_t found = 0;
    expect_all_genuine(events, clean.reports, &found);
    // Reports 0..4 and 7..11 at least: the cut one may take the one after it along.
    EXPECT_GE(found, 10u) << "cut to " << keep;
    EXPECT_LE(found, 11u) << "cut to " << keep;
    EXPECT_TRUE(decoder.synchronized()) << "cut to " << keep;
    EXPECT_GT(decoder.counters().malformed + decoder.counters().bytes_discarded, 0u) << "cut to " << keep;
  }
  // Cut at the end of a connection: counted when it closes.
  vrpn::StreamDecoder decoder;
  decode_all(clean.bytes.substr(0, clean.bytes.size() - 10), decoder);
  EXPECT_GT(decoder.buffered(), 0u);
  decoder.finish();
  EXPECT_EQ(decoder.counters().malformed, 1u);
  EXPECT_EQ(decoder.buffered(), 0u);
}

TEST(VrpnProtocol, ImpossibleLengthsLoseSyncInsteadOfWaiting) {
  const ScriptedStream clean = scripted_stream(6);
  for (const char* length : {"00 00 00 00", "00 00 00 17", "00 00 fa 01", "ff ff ff ff", "00 00 00 59"}) {
    // Report 3's length field replaced; a length of 89 claims a Pos_Quat of 65 bytes.
    std::string stream = clean.bytes;
    const std::size_t at = clean.ends[2];
    stream.replace(at, 4, hex(length));
    vrpn::StreamDecoder decoder;
    const auto events = decode_all(stream, decoder);
    std::size_t found = 0;
    expect_all_genuine(events, clean.reports, &found);
    EXPECT_EQ(found, 5u) << length;  // all but the damaged one, without waiting for 64 kB
    EXPECT_EQ(decoder.buffered(), 0u) << length;
    EXPECT_EQ(decoder.counters().resyncs, 1u) << length;
  }
}

TEST(VrpnProtocol, DatagramsCarrySeveralMessagesAndSkipUndescribedOnes) {
  vrpn::StreamDecoder decoder(false);
  std::string setup;
  vrpn::encode_description(setup, -1, 3, "Tracker0", {});
  vrpn::encode_description(setup, -2, 9, vrpn::type_name::pos_quat, {});
  std::vector<vrpn::Event> events;
  decoder.feed(setup, events);
  vrpn::PosQuat r;
  r.sensor = 1;
  std::string datagram;
  vrpn::encode_message(datagram, {5, 6}, 3, 9, vrpn::pos_quat_payload(r));
  vrpn::encode_message(datagram, {5, 6}, 3, 10, vrpn::pos_quat_payload(r));  // type 10 never described
  r.sensor = 2;
  vrpn::encode_message(datagram, {5, 7}, 3, 9, vrpn::pos_quat_payload(r));
  decoder.feed_datagram(datagram, events);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].pose.sensor, 1);
  EXPECT_EQ(events[1].pose.sensor, 2);
  EXPECT_EQ(decoder.counters().undescribed, 1u);
  decoder.feed_datagram(datagram.substr(0, 50), events);  // a datagram cut short
  EXPECT_EQ(decoder.counters().malformed, 1u);
}

TEST(VrpnProtocol, TheLobNamesAnAddressAndAPort) {
  EXPECT_EQ(vrpn::encode_lob("127.0.0.1", 45678), std::string("127.0.0.1 45678\0", 16));
  const auto lob = vrpn::decode_lob(std::string("127.0.0.1 45678\0", 16));
  ASSERT_TRUE(lob);
  EXPECT_EQ(lob->host, "127.0.0.1");
  EXPECT_EQ(lob->port, 45678);
  EXPECT_TRUE(vrpn::decode_lob("myhost 2000"));
  EXPECT_FALSE(vrpn::decode_lob("127.0.0.1 80"));  // below 1024
  EXPECT_FALSE(vrpn::decode_lob("my-host 2000"));  // only letters, digits and '.'
  EXPECT_FALSE(vrpn::decode_lob("127.0.0.1:2000"));
  EXPECT_FALSE(vrpn::decode_lob("127.0.0.1 70000"));
  EXPECT_FALSE(vrpn::decode_lob(std::string("127.0.0.1 2000\0x", 16)));
}

TEST(VrpnDevice, ParsesTheNamesUsersWrite) {
  auto d = parse_vrpn_device("Tracker0@localhost");
  EXPECT_EQ(d.sender, "Tracker0");
  EXPECT_EQ(d.host, "localhost");
  EXPECT_EQ(d.port, 3883);
  EXPECT_FALSE(d.direct_tcp);
  d = parse_vrpn_device("Tracker0@host:3884");
  EXPECT_EQ(d.host, "host");
  EXPECT_EQ(d.port, 3884);
  d = parse_vrpn_device("Tracker0@tcp://10.0.0.5:3883");
  EXPECT_TRUE(d.direct_tcp);
  EXPECT_EQ(d.host, "10.0.0.5");
  EXPECT_EQ(d.to_string(), "Tracker0@tcp://10.0.0.5:3883");
  d = parse_vrpn_device("DTrack@tcp:lab-pc:4000");
  EXPECT_TRUE(d.direct_tcp);
  EXPECT_EQ(d.host, "lab-pc");
  EXPECT_EQ(d.port, 4000);
  d = parse_vrpn_device("Wand@x-vrpn://vicon.local");
  EXPECT_FALSE(d.direct_tcp);
  EXPECT_EQ(d.host, "vicon.local");
  EXPECT_EQ(d.port, 3883);
  EXPECT_EQ(parse_vrpn_device("Rigid Body 1@localhost").sender, "Rigid Body 1");
}

TEST(VrpnDevice, MalformedNamesAreRefusedSayingWhy) {
  auto message = [](std::string_view text) -> std::string {
    try {
      parse_vrpn_device(text);
    } catch (const InvalidInput& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_THAT(message("localhost:3883"), HasSubstr("expected Sender@host"));
  EXPECT_THAT(message("@localhost"), HasSubstr("no device (sender) name"));
  EXPECT_THAT(message("Tracker0@"), HasSubstr("no host"));
  EXPECT_THAT(message("Tracker0@tcp://"), HasSubstr("no host"));
  EXPECT_THAT(message("Tracker0@host:"), HasSubstr("port ''"));
  EXPECT_THAT(message("Tracker0@host:0"), HasSubstr("1..65535"));
  EXPECT_THAT(message("Tracker0@host:65536"), HasSubstr("1..65535"));
  EXPECT_THAT(message("Tracker0@host:38x3"), HasSubstr("'38x3'"));
  EXPECT_THAT(message("Tracker0@udp://host"), HasSubstr("unknown scheme 'udp://'"));
  EXPECT_THAT(message("Tracker0@a@b"), HasSubstr("more than one '@'"));
  EXPECT_THAT(message("Tracker0@my host"), HasSubstr("holds ' '"));
  EXPECT_THAT(message("Tracker0@tcp://host:3883/"), HasSubstr("'3883/'"));
  EXPECT_THAT(message("Tracker0@[::1]:3883"), HasSubstr("IPv6"));
  EXPECT_THAT(message(std::string(96, 'T') + "@host"), HasSubstr("95"));

  VrpnConfig bad;
  bad.object_sensor = 0;
  EXPECT_THROW(VrpnSource{bad}, InvalidInput);  // both roles on sensor 0
  bad = {};
  bad.button = "Button0@otherhost";
  try {
    VrpnSource source(bad);
    ADD_FAILURE() << "a button on another server was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_THAT(e.what(), HasSubstr("not on the tracker's server"));
  }
  bad = {};
  bad.paint_button = 256;
  EXPECT_THROW(VrpnSource{bad}, InvalidInput);
}

// ---- The client against the emulator on loopback ----

//! Two short strokes on the 6-inch ball: about 1.4 s of script.
std::shared_ptr<VirtualWorld> stroke_world() {
  HandScript script;
  script.kind = HandScript::Kind::strokes;
  script.strokes = {{{0, 0, 1}, {0.2, 0, 0.98}}, {{1, 0, 0}, {0.98, 0.2, 0}}};
  script.approach_s = 0.2;
  script.lift_s = 0.15;
  return test_rig::sphere_world(script);
}

class VrpnRig {
 public:
  VrpnRig(std::shared_ptr<const VirtualWorld> world, VrpnEmulatorConfig config) : world_(world) {
    config.port = 0;
    server_ = std::make_unique<VrpnEmulator>(std::move(world), config);
    server_->set_emission_callback([this](const VrpnEmission& e) {
      std::lock_guard lock(mutex_);
      emissions_.push_back(e);
    });
    server_->start();
  }
  ~VrpnRig() { server_->stop(); }
  VrpnEmulator& server() { return *server_; }
  const VirtualWorld& world() const { return *world_; }
  std::vector<VrpnEmission> emissions() {
    std::lock_guard lock(mutex_);
    return emissions_;
  }
  VrpnConfig client(bool direct = true) const {
    VrpnConfig c;
    c.tracker = std::string("Tracker0@") + (direct ? "tcp://" : "") + "127.0.0.1:" + std::to_string(server_->port());
    c.button = "Button0";
    c.reconnect_initial = std::chrono::milliseconds(50);
    c.reconnect_max = std::chrono::milliseconds(200);
    c.connect_timeout = std::chrono::milliseconds(3000);
    return c;
  }

 private:
  std::shared_ptr<const VirtualWorld> world_;
  std::unique_ptr<VrpnEmulator> server_;
  std::mutex mutex_;
  std::vector<VrpnEmission> emissions_;
};

// Status changes as the callback saw them.
class StatusLog {
 public:
  void attach(PoseSource& source) {
    source.set_status_callback([this](SourceStatus s, std::string_view message) {
      std::lock_guard lock(mutex_);
      log_.emplace_back(s, std::string(message));
    });
  }
  std::vector<SourceStatus> statuses() {
    std::lock_guard lock(mutex_);
    std::vector<SourceStatus> out;
    for (const auto& [s, m] : log_) out.push_back(s);
    return out;
  }
  //! True when `wanted` occurs in order (not necessarily adjacent).
  bool saw_in_order(const std::vector<SourceStatus>& wanted) {
    const auto all = statuses();
    std::size_t k = 0;
    for (SourceStatus s : all) {
      if (k < wanted.size() && s == wanted[k]) ++k;
    }
    return k == wanted.size();
  }

 private:
  std::mutex mutex_;
  std::vector<std::pair<SourceStatus, std::string>> log_;
};

std::int64_t server_us_of(const PoseSample& s, const VrpnClockAnchor& anchor) {
  return anchor.first_server_us + static_cast<std::int64_t>(std::llround((s.t_s - anchor.first_t_s) * 1e6));
}

struct Matched {
  PoseSample sample;
  VrpnEmission emission;
};

// Pairs each sample with the emission of its sensor and server timestamp; unmatched samples fail the test.
std::vector<Matched> match(const std::vector<PoseSample>& samples, const std::vector<VrpnEmission>& emissions,
                           const VrpnClockAnchor& anchor, int stylus_sensor, int object_sensor) {
  std::map<std::pair<int, std::int64_t>, VrpnEmission> by_key;
  for (const auto& e : emissions) by_key[{e.sensor, e.time.total_microseconds()}] = e;
  std::vector<Matched> out;
  for (const auto& s : samples) {
    const int sensor = s.station == 1 ? stylus_sensor : object_sensor;
    const auto it = by_key.find({sensor, server_us_of(s, anchor)});
    if (it == by_key.end()) {
      ADD_FAILURE() << "a sample of station " << s.station << " at t_s " << s.t_s << " matches no report sent";
      continue;
    }
    out.push_back({s, it->second});
  }
  return out;
}

TEST(VrpnSource, ReceivesTheScriptOverTcpWithStationsPerRoleAndTheServersClock) {
  VrpnEmulatorConfig config;
  config.stylus_sensor = 3;
  config.object_sensor = 0;
  config.other_sensors = {1};
  config.paint_button = 1;
  config.rate_hz = 200;
  VrpnRig rig(stroke_world(), config);
  VrpnConfig c = rig.client();
  c.stylus_sensor = 3;
  c.object_sensor = 0;
  c.paint_button = 1;
  VrpnSource source(c);
  EXPECT_EQ(source.units(), LengthUnit::m);
  source.start();
  const double end_s = rig.world().script_duration_s();
  const auto samples = test_rig::collect(source, [&](const std::vector<PoseSample>&) { return rig.server().script_time_s() > end_s; });
  source.stop();
  rig.server().stop();
  ASSERT_GT(samples.size(), 100u);
  const auto anchor = source.clock_anchor();
  ASSERT_TRUE(anchor);
  const auto matched = match(samples, rig.emissions(), *anchor, 3, 0);
  ASSERT_EQ(matched.size(), samples.size());
  std::size_t stylus = 0, object = 0, pressed = 0;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const auto& [s, e] = matched[i];
    EXPECT_TRUE(s.station == 1 || s.station == 2);
    // Doubles on the wire: bit for bit.
    EXPECT_EQ(s.position, e.position_m);
    EXPECT_LT((s.orientation.coeffs() - e.orientation.coeffs()).norm(), 1e-15);
    EXPECT_EQ(s.pressed, s.station == 1 && e.pressed);
    EXPECT_EQ(s.force, 0.0f);
    (s.station == 1 ? stylus : object) += 1;
    pressed += s.pressed ? 1 : 0;
    // Spacing is the server's, to the microsecond.
    if (i > 0) {
      const double server_dt = static_cast<double>(e.time.total_microseconds() - matched[i - 1].emission.time.total_microseconds()) * 1e-6;
      EXPECT_NEAR(s.t_s - matched[i - 1].sample.t_s, server_dt, 1e-9);
    }
  }
  EXPECT_GT(stylus, 100u);
  EXPECT_LE(stylus - object, 1u);  // one of each per cycle (the last may be on its way)
  EXPECT_LE(object, stylus);
  EXPECT_GT(pressed, 10u);
  EXPECT_LT(pressed, stylus);
  EXPECT_GT(source.ignored_reports(), 0u);  // sensor 1 belongs to neither role
  EXPECT_GT(source.pongs(), 0u);
  const auto counters = source.counters();
  EXPECT_EQ(counters.malformed, 0u);
  EXPECT_EQ(counters.bytes_discarded, 0u);
  EXPECT_EQ(counters.disconnects, 0u);
}

TEST(VrpnSource, EndToEndTheSamplesAreTheVirtualWorldsScriptInMetres) {
  // What the virtual Fastrak reports (its truth: the world's hand tip and the object's sensor, in inches)
  // is what arrives through VRPN after the unit conversion, pose for pose; and the pressed tips are the
  // strokes on the mesh.
  VrpnEmulatorConfig config;
  config.rate_hz = 200;
  VrpnRig rig(stroke_world(), config);
  VrpnConfig c = rig.client();
  c.object_sensor = 1;
  VrpnSource source(c);
  source.start();
  const double end_s = rig.world().script_duration_s();
  const auto samples = test_rig::collect(source, [&](const std::vector<PoseSample>&) { return rig.server().script_time_s() > end_s; });
  source.stop();
  rig.server().stop();
  const auto anchor = source.clock_anchor();
  ASSERT_TRUE(anchor);
  const auto matched = match(samples, rig.emissions(), *anchor, 0, 1);
  ASSERT_GT(matched.size(), 200u);
  const VirtualWorld& world = rig.world();
  std::size_t on_stroke = 0, pressed = 0;
  double script_end = 0;
  for (const auto& [s, e] : matched) {
    script_end = std::max(script_end, e.script_t_s);
    const Eigen::Vector3d inches = s.position / 0.0254;
    if (s.station == 1) {
      const HandState hand = world.hand(e.script_t_s);
      EXPECT_LT((inches - hand.tip).norm(), 1e-9);
      EXPECT_LT(std::abs(std::abs(s.orientation.dot(hand.orientation)) - 1), 1e-12);
      EXPECT_EQ(s.pressed, hand.pressed);
      if (!s.pressed) continue;
      ++pressed;
      // The painted point, in mesh coordinates, lies on one of the strokes.
      const Eigen::Vector3d p = world.tracker_from_mesh(e.script_t_s).inverse().apply(hand.tip);
      EXPECT_LT((world.mesh_from_tracker().apply(inches) - p).norm(), 1e-9);
      double best = 1e9;
      for (const auto& stroke : world.script().strokes) {
        const Eigen::Vector3d a = stroke[0], b = stroke[1];
        const double u = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
        best = std::min(best, (a + u * (b - a) - p).norm());
      }
      on_stroke += best < 1e-6 ? 1 : 0;
    } else {
      const RigidPose sensor = world.object_sensor(e.script_t_s);
      EXPECT_LT((inches - sensor.position).norm(), 1e-9);
      EXPECT_LT(std::abs(std::abs(s.orientation.dot(sensor.orientation)) - 1), 1e-12);
      EXPECT_FALSE(s.pressed);
    }
  }
  EXPECT_GT(pressed, 20u);
  EXPECT_EQ(on_stroke, pressed);
  EXPECT_GE(script_end, end_s - 0.05);  // the whole script came through
}

TEST(VrpnSource, ThePlainNameLobsAndTheServerConnectsBack) {
  VrpnRig rig(stroke_world(), {});
  VrpnSource source(rig.client(false));
  source.start();
  const auto samples = test_rig::collect(source, [](const std::vector<PoseSample>& s) { return s.size() >= 60; });
  source.stop();
  ASSERT_GE(samples.size(), 60u);
  EXPECT_GE(rig.server().stats().lob_callbacks, 1u);
  std::size_t stylus = 0;
  for (const auto& s : samples) stylus += s.station == 1 ? 1 : 0;
  EXPECT_EQ(stylus, samples.size());  // the object's sensor was not asked for
  const auto anchor = source.clock_anchor();
  ASSERT_TRUE(anchor);
  const auto matched = match(samples, rig.emissions(), *anchor, 0, 1);
  EXPECT_EQ(matched.size(), samples.size());
  for (const auto& [s, e] : matched) EXPECT_EQ(s.position, e.position_m);
}

TEST(VrpnSource, ReconnectsAfterTheServerDropsTheLink) {
  VrpnEmulatorConfig config;
  config.faults.disconnect_at_s = 0.4;
  VrpnRig rig(stroke_world(), config);
  VrpnSource source(rig.client());
  StatusLog log;
  log.attach(source);
  source.start();
  std::size_t after = 0;
  const auto samples = test_rig::collect(source, [&](const std::vector<PoseSample>&) {
    if (source.counters().reconnects > 0) ++after;
    return after > 30;
  });
  source.stop();
  EXPECT_TRUE(log.saw_in_order({SourceStatus::connecting, SourceStatus::running, SourceStatus::disconnected,
                                SourceStatus::connecting, SourceStatus::running}));
  const auto counters = source.counters();
  EXPECT_EQ(counters.disconnects, 1u);
  EXPECT_EQ(counters.reconnects, 1u);
  EXPECT_EQ(rig.server().stats().connections, 2u);
  EXPECT_GT(after, 30u);
  // Both links' samples carry the server's clock through the one anchor.
  const auto anchor = source.clock_anchor();
  ASSERT_TRUE(anchor);
  EXPECT_EQ(match(samples, rig.emissions(), *anchor, 0, 1).size(), samples.size());
}

TEST(VrpnSource, GarbageAndTruncatedReportsAreCountedNotFatal) {
  VrpnEmulatorConfig config;
  config.rate_hz = 400;
  config.faults.garbage_probability = 0.1;
  config.faults.truncate_probability = 0.05;
  config.seed = 11;
  VrpnRig rig(stroke_world(), config);
  VrpnConfig c = rig.client();
  c.object_sensor = 1;
  VrpnSource source(c);
  source.start();
  const auto samples = test_rig::collect(source, [](const std::vector<PoseSample>& s) { return s.size() >= 600; });
  source.stop();
  rig.server().stop();
  ASSERT_GE(samples.size(), 600u);
  const auto anchor = source.clock_anchor();
  ASSERT_TRUE(anchor);
  // Every sample is a report that was sent whole, unchanged.
  const auto matched = match(samples, rig.emissions(), *anchor, 0, 1);
  EXPECT_EQ(matched.size(), samples.size());
  std::size_t cut = 0;
  for (const auto& [s, e] : matched) {
    EXPECT_EQ(s.position, e.position_m);
    // A report cut within its last double (w), whose successor had not arrived yet, may pass with w's tail
    // taken from the next message, within the quaternion's 1% norm check (vrpn_protocol.h); all others are
    // bit for bit.
    if (e.truncated) {
      EXPECT_GT(e.bytes_sent, 80u);
      EXPECT_LT((s.orientation.coeffs() - e.orientation.coeffs()).norm(), 0.03);
      ++cut;
    } else {
      EXPECT_LT((s.orientation.coeffs() - e.orientation.coeffs()).norm(), 1e-15);
    }
  }
  EXPECT_LT(cut, rig.server().stats().truncated);
  const auto stats = rig.server().stats();
  ASSERT_GT(stats.garbage_bursts, 5u);
  ASSERT_GT(stats.truncated, 5u);
  const auto counters = source.counters();
  EXPECT_GT(counters.bytes_discarded, 0u);
  EXPECT_GT(counters.resyncs, 0u);
  EXPECT_EQ(counters.disconnects, 0u);
  EXPECT_EQ(source.status(), SourceStatus::stopped);
  // Most whole reports got through: each fault costs at most the message after it.
  const std::size_t sent_whole = 2 * stats.reports_sent;  // upper bound of what 600 samples could be out of
  EXPECT_GT(samples.size() * 2, sent_whole / 2);
}

TEST(VrpnSource, APausedServerStallsTheSourceUntilItResumes) {
  VrpnEmulatorConfig config;
  config.faults.pause_at_s = 0.3;
  config.faults.pause_for_s = 0.9;
  VrpnRig rig(stroke_world(), config);
  VrpnConfig c = rig.client();
  c.silence_timeout = std::chrono::milliseconds(300);
  VrpnSource source(c);
  StatusLog log;
  log.attach(source);
  source.start();
  const auto samples = test_rig::collect(source, [&](const std::vector<PoseSample>&) { return rig.server().script_time_s() > 1.5; });
  source.stop();
  EXPECT_TRUE(log.saw_in_order({SourceStatus::running, SourceStatus::stalled, SourceStatus::running}));
  EXPECT_EQ(source.counters().disconnects, 0u);
  const auto anchor = source.clock_anchor();
  ASSERT_TRUE(anchor);
  const auto matched = match(samples, rig.emissions(), *anchor, 0, 1);
  std::size_t before = 0, during = 0, after = 0;
  for (const auto& m : matched) {
    const double t = m.emission.script_t_s;
    (t < 0.3 ? before : t < 1.2 ? during : after) += 1;
  }
  EXPECT_GT(before, 10u);
  EXPECT_EQ(during, 0u);
  EXPECT_GT(after, 10u);
}

TEST(VrpnSource, ASilenceLongerThanTheDeadTimeoutReconnects) {
  // The server neither reports nor answers pings: the link is taken for dead, dropped and made again (the
  // new link's greeting waits for the pause to end).
  VrpnEmulatorConfig config;
  config.faults.pause_at_s = 0.2;
  config.faults.pause_for_s = 1.0;
  VrpnRig rig(stroke_world(), config);
  VrpnConfig c = rig.client(false);  // through the lob, which the server answers again
  c.silence_timeout = std::chrono::milliseconds(150);
  c.dead_timeout = std::chrono::milliseconds(500);
  VrpnSource source(c);
  StatusLog log;
  log.attach(source);
  source.start();
  test_rig::collect(source, [&](const std::vector<PoseSample>&) {
    return source.counters().reconnects > 0 && rig.server().script_time_s() > 1.5;
  });
  source.stop();
  EXPECT_TRUE(log.saw_in_order({SourceStatus::running, SourceStatus::stalled, SourceStatus::disconnected,
                                SourceStatus::connecting, SourceStatus::running}));
  EXPECT_EQ(source.counters().disconnects, 1u);
  EXPECT_EQ(source.counters().reconnects, 1u);
  EXPECT_GE(rig.server().stats().lob_callbacks, 2u);
}

TEST(VrpnSource, AServerOfAnotherMajorVersionFailsWithAClearMessage) {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(listener, 1), 0);
  socklen_t len = sizeof addr;
  ::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len);
  std::thread server([listener] {
    const int fd = ::accept(listener, nullptr, nullptr);
    if (fd < 0) return;
    std::string cookie = vrpn::encode_cookie();
    cookie.replace(11, 5, "08.01");
    (void)::send(fd, cookie.data(), cookie.size(), MSG_NOSIGNAL);
    char buffer[64];
    (void)::recv(fd, buffer, sizeof buffer, 0);  // the client's cookie
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ::close(fd);
  });
  VrpnConfig c;
  c.tracker = "Tracker0@tcp://127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  VrpnSource source(c);
  source.start();
  EXPECT_TRUE(eventually([&] { return source.status() == SourceStatus::failed; }, std::chrono::seconds(10)));
  EXPECT_THAT(source.status_message(), HasSubstr("08.01"));
  EXPECT_THAT(source.status_message(), HasSubstr("07.38"));
  source.stop();
  server.join();
  ::close(listener);
}

TEST(VrpnSource, NoServerMeansDisconnectedAndRetrying) {
  // A port nobody listens on: bound, never listened, then closed.
  const int probe = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(probe, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  ::getsockname(probe, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(probe);
  VrpnConfig c;
  c.tracker = "Tracker0@tcp://127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  c.reconnect_initial = std::chrono::milliseconds(20);
  c.reconnect_max = std::chrono::milliseconds(40);
  VrpnSource source(c);
  StatusLog log;
  log.attach(source);
  source.start();
  EXPECT_TRUE(eventually([&] {
    return log.saw_in_order({SourceStatus::connecting, SourceStatus::disconnected, SourceStatus::connecting,
                             SourceStatus::disconnected});
  }, std::chrono::seconds(10)));
  EXPECT_THAT(source.status_message(), HasSubstr("127.0.0.1"));
  source.stop();
  EXPECT_EQ(source.status(), SourceStatus::stopped);
}

// ---- The fuzz target's seeds (fuzz/corpus/vrpn/), made by the encoders ----

// Byte 0 is the target's mode (bit 0: a cookie first; bits 1-4: read size), then the stream.
std::map<std::string, std::string> vrpn_fuzz_seeds() {
  const vrpn::TimeValue t{1700000000, 250000};
  std::string greeting = vrpn::encode_cookie();
  vrpn::encode_description(greeting, -1, 0, vrpn::kControlSender, t);
  vrpn::encode_description(greeting, -1, 1, "Tracker0", t);
  vrpn::encode_description(greeting, -1, 2, "Button0", t);
  const std::vector<std::string_view> types{vrpn::type_name::pos_quat, vrpn::type_name::velocity, vrpn::type_name::ping,
                                            vrpn::type_name::pong,     vrpn::type_name::text,     vrpn::type_name::button_change,
                                            vrpn::type_name::button_states};
  for (std::size_t i = 0; i < types.size(); ++i) vrpn::encode_description(greeting, -2, static_cast<std::int32_t>(i), types[i], t);
  vrpn::encode_message(greeting, t, 2, 6, vrpn::button_states_payload({false, true, false}));
  std::vector<std::string> reports;
  for (int i = 0; i < 6; ++i) {
    vrpn::PosQuat r;
    r.sensor = i % 2;
    r.position = {0.1 * i, -0.25, 0.5 + 0.01 * i};
    r.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(0, 1, 1).normalized()));
    std::string m;
    vrpn::encode_message(m, {t.seconds, t.microseconds + 8000 * i}, 1, 0, vrpn::pos_quat_payload(r), static_cast<std::uint32_t>(i));
    if (i % 2 == 0) vrpn::encode_message(m, t, 1, 1, std::string(72, '\0'));
    reports.push_back(m);
  }
  std::string tail;
  vrpn::encode_message(tail, t, 2, 5, vrpn::button_change_payload(1, false));
  vrpn::encode_message(tail, t, 1, 3, {});
  vrpn::encode_message(tail, t, 1, 4, vrpn::text_payload(1, "No response from server"));
  std::string all = greeting;
  for (const auto& r : reports) all += r;
  all += tail;

  std::map<std::string, std::string> seeds;
  seeds["server-stream"] = std::string(1, '\x01') + all;
  seeds["server-stream-5-byte-reads"] = std::string(1, static_cast<char>(0x01 | (5 << 1))) + all;
  std::string garbage = greeting;
  for (const auto& r : reports) garbage += r + std::string("\xde\xad\xbe\xef\x00\x00\x00\x19garbage", 15);
  seeds["garbage"] = std::string(1, static_cast<char>(0x01 | (3 << 1))) + garbage + tail;
  std::string cut = greeting + reports[0] + reports[1].substr(0, 50) + reports[2] + reports[3] + reports[4].substr(0, 30);
  seeds["truncated"] = std::string(1, '\x01') + cut;
  // Messages alone, numbered as the target's datagram decoder's descriptions.
  std::string datagram;
  vrpn::PosQuat r;
  r.sensor = 2;
  r.position = {1, 2, 3};
  vrpn::encode_message(datagram, t, 0, 0, vrpn::pos_quat_payload(r));
  vrpn::encode_message(datagram, t, 1, 1, vrpn::button_change_payload(0, true));
  vrpn::encode_message(datagram, t, 1, 2, vrpn::button_states_payload({true, false}));
  seeds["datagram"] = std::string(1, '\0') + datagram;
  std::string client = vrpn::encode_cookie();
  vrpn::encode_description(client, -1, 0, "Tracker0", t);
  vrpn::encode_description(client, -2, 0, vrpn::type_name::ping, t);
  vrpn::encode_message(client, t, 0, 0, {});
  seeds["client-stream"] = std::string(1, '\x01') + client;
  std::string lob_server = vrpn::encode_cookie();
  vrpn::encode_udp_description(lob_server, "127.0.0.1", 3883, t);
  lob_server += all.substr(vrpn::kCookieBytes);
  seeds["lob-server-stream"] = std::string(1, '\x01') + lob_server;
  seeds["lob"] = std::string(1, '\0') + vrpn::encode_lob("127.0.0.1", 45678);
  std::string other_version = vrpn::encode_cookie();
  other_version.replace(11, 5, "08.01");
  seeds["other-version"] = std::string(1, '\x01') + other_version + all.substr(vrpn::kCookieBytes);
  return seeds;
}

TEST(VrpnFuzzSeeds, TheCommittedSeedsAreTheEncodersOutput) {
  // SCANPAINT_WRITE_FUZZ_SEEDS=1 rewrites them (after a change to the encoders).
  const std::filesystem::path dir = std::filesystem::path(SCANPAINT_SOURCE_DIR) / "fuzz" / "corpus" / "vrpn";
  const auto seeds = vrpn_fuzz_seeds();
  if (std::getenv("SCANPAINT_WRITE_FUZZ_SEEDS")) {
    std::filesystem::create_directories(dir);
    for (const auto& [name, bytes] : seeds) std::ofstream(dir / name, std::ios::binary) << bytes;
  }
  for (const auto& [name, bytes] : seeds) {
    std::ifstream in(dir / name, std::ios::binary);
    ASSERT_TRUE(in) << (dir / name) << " is missing; run with SCANPAINT_WRITE_FUZZ_SEEDS=1";
    const std::string committed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(committed, bytes) << name;
  }
  // The server stream decodes whole: a seed that the decoder refused would explore nothing.
  vrpn::StreamDecoder decoder;
  std::vector<vrpn::Event> events;
  decoder.feed(std::string_view(seeds.at("server-stream")).substr(1), events);
  std::size_t poses = 0;
  for (const auto& e : events) poses += e.kind == vrpn::Event::Kind::pos_quat ? 1 : 0;
  EXPECT_EQ(poses, 6u);
  EXPECT_EQ(decoder.counters().malformed + decoder.counters().bytes_discarded, 0u);
}

// ---- `scanpaint emulate vrpn`, run as a user would ----

TEST(VrpnCli, EmulateVrpnServesTheStrokesAndWritesTheTruthInMetres) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(1), dir / "ball.ply");
  {
    std::ofstream strokes(dir / "strokes.csv");
    strokes << "stroke,x,y,z\n1,0,0,1\n1,0.2,0,0.98\n";
  }
  const std::vector<std::string> argv{scanpaint::test::cli_path(), "emulate", "vrpn", "--object", (dir / "ball.ply").string(),
                                      "--port", "0", "--port-file", (dir / "port").string(), "--truth",
                                      (dir / "truth.json").string(), "--strokes", (dir / "strokes.csv").string(),
                                      "--mesh-units", "in", "--object-sensor", "1", "--exit-when-done", "--duration", "60"};
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, args[0], nullptr, nullptr, args.data(), environ), 0);
  std::uint16_t port = 0;
  ASSERT_TRUE(eventually([&] {
    std::ifstream in(dir / "port");
    int p = 0;
    if (in >> p) port = static_cast<std::uint16_t>(p);
    return port != 0;
  }));
  VrpnConfig c;
  c.tracker = "Tracker0@127.0.0.1:" + std::to_string(port);  // the plain name: the emulator answers the lob
  c.button = "Button0";
  c.object_sensor = 1;
  c.reconnect_initial = std::chrono::milliseconds(50);
  VrpnSource source(c);
  source.start();
  const auto samples = test_rig::collect(source, [&](const std::vector<PoseSample>&) {
    return source.status() == SourceStatus::disconnected && source.counters().samples > 0;
  });
  source.stop();
  int status = 0;
  bool exited = false;
  for (int i = 0; i < 3000 && !exited; ++i) {
    exited = ::waitpid(pid, &status, WNOHANG) == pid;
    if (!exited) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!exited) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  EXPECT_TRUE(exited && WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::size_t pressed = 0, object = 0;
  for (const auto& s : samples) {
    pressed += s.pressed ? 1 : 0;
    object += s.station == 2 ? 1 : 0;
  }
  // One stroke of 0.2 in at 3 in/s at 120 Hz: about 8 pressed samples.
  EXPECT_GT(pressed, 4u);
  EXPECT_GT(object, 20u);
  // The truth maps the pressed tips' metre positions onto the stroke in mesh coordinates.
  std::ifstream in(dir / "truth.json");
  const auto truth = nlohmann::json::parse(in);
  EXPECT_EQ(truth["tracker_units"], "m");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) m(r, k) = truth["mesh_from_tracker"][static_cast<std::size_t>(r)][static_cast<std::size_t>(k)].get<double>();
  const Eigen::Vector3d a(0, 0, 1), b(0.2, 0, 0.98);
  for (const auto& s : samples) {
    if (!s.pressed) continue;
    const Eigen::Vector3d p = (m * s.position.homogeneous()).head<3>();
    const double u = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    EXPECT_LT((a + u * (b - a) - p).norm(), 1e-6) << p.transpose();
  }
}

TEST(VrpnCli, EmulateListsVrpnAmongTheDevices) {
  const auto none = scanpaint::test::run({scanpaint::test::cli_path(), "emulate"});
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_THAT(none.err, HasSubstr("vrpn"));
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(1), dir / "ball.ply");
  const auto bad = scanpaint::test::run({scanpaint::test::cli_path(), "emulate", "vrpn", "--object", (dir / "ball.ply").string(),
                                          "--port", "0", "--faults", "garbage=2", "--duration", "1"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("garbage=2"));
}

}  // namespace
}  // namespace scanpaint::tracking
