// The replay source and the recorder, and the OpenTrack UDP receiver on loopback.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstring>

#include "core/errors.h"
#include "emulator_rig.h"
#include "tracking/fastrak_protocol.h"
#include "tracking/opentrack_source.h"
#include "tracking/replay_source.h"

namespace scanpaint::tracking {
namespace {

using test_rig::eventually;

std::vector<PoseSample> log_of(std::size_t n, double rate_hz) {
  std::vector<PoseSample> out;
  for (std::size_t i = 0; i < n; ++i) {
    PoseSample s;
    s.t_s = 1.0 + static_cast<double>(i) / rate_hz;
    s.position = {static_cast<double>(i), 0.5 * static_cast<double>(i), -1.0};
    s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * static_cast<double>(i), Eigen::Vector3d::UnitZ()));
    s.pressed = i % 10 < 5;
    out.push_back(s);
  }
  return out;
}

TEST(Replay, AsFastAsTheConsumerLosesNothingThroughASmallQueue) {
  const auto log = log_of(2000, 120);
  ReplayConfig config;
  config.speed = 0;
  config.queue_capacity = 8;
  ReplaySource replay(log, config);
  replay.start();
  std::vector<PoseSample> got;
  while (got.size() < log.size()) {
    auto s = replay.pop_for(std::chrono::seconds(10));
    if (!s) break;
    got.push_back(*s);
  }
  ASSERT_TRUE(eventually([&] { return replay.status() == SourceStatus::finished; }));
  ASSERT_EQ(got.size(), log.size());
  for (std::size_t i = 0; i < log.size(); ++i) {
    EXPECT_EQ(got[i].t_s, log[i].t_s);
    EXPECT_EQ(got[i].position, log[i].position);
    EXPECT_EQ(got[i].pressed, log[i].pressed);
  }
  EXPECT_EQ(replay.counters().queue_dropped, 0u);
  EXPECT_EQ(replay.age_summary().count, log.size());
}

TEST(Replay, ScaledSpeedKeepsTheRecordedSpacing) {
  // 0.5 s of samples at 4x: the deliveries are spread over at least 0.125 s (sleeping never ends early).
  const auto log = log_of(61, 120);
  ReplayConfig config;
  config.speed = 4;
  ReplaySource replay(log, config);
  replay.start();
  std::vector<PoseSample> got;
  while (got.size() < log.size()) {
    auto s = replay.pop_for(std::chrono::seconds(10));
    if (!s) break;
    got.push_back(*s);
  }
  ASSERT_EQ(got.size(), log.size());
  const double spread_s = std::chrono::duration<double>(got.back().received - got.front().received).count();
  EXPECT_GE(spread_s, 0.125 - 0.002);
  for (std::size_t i = 1; i < got.size(); ++i) {
    const double due = (log[i].t_s - log[0].t_s) / 4;
    EXPECT_GE(std::chrono::duration<double>(got[i].received - got[0].received).count(), due - 0.002);
  }
}

TEST(Replay, LoopingKeepsTimeMovingForward) {
  ReplayConfig config;
  config.speed = 0;
  config.loop = true;
  ReplaySource replay(log_of(10, 100), config);
  replay.start();
  std::vector<PoseSample> got;
  while (got.size() < 35) {
    if (auto s = replay.pop_for(std::chrono::seconds(10))) got.push_back(*s);
    else break;
  }
  replay.stop();
  ASSERT_GE(got.size(), 35u);
  for (std::size_t i = 1; i < got.size(); ++i) EXPECT_GT(got[i].t_s, got[i - 1].t_s);
  EXPECT_NEAR(got[10].t_s - got[9].t_s, 0.01, 1e-9);
  EXPECT_THROW(ReplaySource(log_of(3, 100), ReplayConfig{-1.0, false, LengthUnit::in, 16}), InvalidInput);
}

TEST(Recorder, RecordsASourceToPosesCsvThatReadsBack) {
  scanpaint::test::TempDir dir;
  const auto log = log_of(300, 120);
  ReplayConfig config;
  config.speed = 0;
  ReplaySource replay(log, config);
  PoseLogRecorder recorder(dir / "poses.csv");
  replay.start();
  const std::size_t n = record_source(replay, recorder, RecordingLimits{});
  recorder.commit();
  EXPECT_EQ(n, log.size());
  const auto back = read_pose_log(dir / "poses.csv");
  ASSERT_EQ(back.size(), log.size());
  for (std::size_t i = 0; i < log.size(); ++i) {
    EXPECT_EQ(back[i].t_s, log[i].t_s);
    EXPECT_EQ(back[i].position, log[i].position);
  }
}

TEST(Recorder, RecordsTheVirtualFastrakWithBothStations) {
  scanpaint::test::TempDir dir;
  VirtualFastrakConfig device;
  device.rate_hz = 240;
  device.baud = 0;
  device.reference_sensor = true;
  test_rig::EmulatorRig rig(test_rig::sphere_world(HandScript{}), device);
  FastrakConfig config = rig.driver_config();
  config.stations = {1, 2};
  FastrakSource driver(config);
  PoseLogRecorder recorder(dir / "poses.csv", true);
  driver.start();
  RecordingLimits limits;
  limits.max_samples = 200;
  limits.max_duration = std::chrono::seconds(30);
  EXPECT_EQ(record_source(driver, recorder, limits), 200u);
  driver.stop();
  recorder.commit();
  const auto back = read_pose_log(dir / "poses.csv");
  ASSERT_EQ(back.size(), 200u);
  std::size_t station2 = 0;
  for (const auto& s : back) station2 += s.station == 2 ? 1 : 0;
  EXPECT_NEAR(static_cast<double>(station2), 100.0, 2.0);
}

class UdpSender {
 public:
  explicit UdpSender(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    addr_.sin_family = AF_INET;
    addr_.sin_port = htons(port);
    ::inet_pton(AF_INET, "127.0.0.1", &addr_.sin_addr);
  }
  ~UdpSender() { ::close(fd_); }
  void send(std::string_view bytes) {
    ASSERT_EQ(::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&addr_), sizeof addr_),
              static_cast<ssize_t>(bytes.size()));
  }
  void send(const std::array<double, 6>& values) {
    const auto packet = encode_opentrack_packet(values);
    send(std::string_view(packet.data(), packet.size()));
  }

 private:
  int fd_ = -1;
  sockaddr_in addr_{};
};

TEST(OpenTrack, PacketIsSixLittleEndianDoubles) {
  // 1.0 = 3FF0000000000000, -2.0 = C000000000000000.
  const auto p = encode_opentrack_packet({1.0, -2.0, 0, 0, 0, 0});
  const unsigned char expected_head[16] = {0, 0, 0, 0, 0, 0, 0xF0, 0x3F, 0, 0, 0, 0, 0, 0, 0, 0xC0};
  EXPECT_EQ(std::memcmp(p.data(), expected_head, 16), 0);
  EXPECT_EQ(decode_opentrack_packet(std::string_view(p.data(), p.size()))->at(1), -2.0);
  EXPECT_FALSE(decode_opentrack_packet(std::string_view(p.data(), 47)));
  auto nan_packet = encode_opentrack_packet({1.0, std::nan(""), 0, 0, 0, 0});
  EXPECT_FALSE(decode_opentrack_packet(std::string_view(nan_packet.data(), nan_packet.size())));
}

TEST(OpenTrack, ReceivesOnLoopbackNewestWinsMalformedDropped) {
  OpenTrackConfig config;
  config.port = 0;  // any free port
  OpenTrackSource source(config);
  ASSERT_NE(source.port(), 0);
  UdpSender sender(source.port());
  // Queued before the thread reads: all of them wait in the socket, and only the newest becomes a sample.
  for (int i = 0; i < 5; ++i) sender.send({1.0 * i, 2, 3, 0, 0, 0});
  sender.send(std::string(47, 'x'));
  sender.send(std::string(49, 'x'));
  sender.send({std::nan(""), 0, 0, 0, 0, 0});
  source.start();
  auto first = source.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(first);
  EXPECT_EQ(first->position, Eigen::Vector3d(4, 2, 3));
  EXPECT_TRUE(eventually([&] { return source.counters().malformed == 3; }));

  sender.send({10, 20, 30, 90, 0, 0});
  auto second = source.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(second);
  EXPECT_EQ(second->position, Eigen::Vector3d(10, 20, 30));
  // Yaw 90: the stylus (+X) turns to +Y, the Fastrak's convention.
  EXPECT_TRUE(stylus_direction(*second).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_LT(second->orientation.angularDistance(fastrak::quaternion_from_euler_deg({90, 0, 0})), 1e-12);
  EXPECT_FALSE(second->pressed);
  EXPECT_EQ(source.units(), LengthUnit::cm);
  source.stop();
  EXPECT_EQ(source.counters().samples, 2u);
}

TEST(OpenTrack, BindErrorsAreReportedAtConstruction) {
  OpenTrackConfig bad;
  bad.address = "not-an-address";
  EXPECT_THROW(OpenTrackSource{bad}, InvalidInput);
  OpenTrackConfig first;
  first.port = 0;
  OpenTrackSource taken(first);
  OpenTrackConfig second;
  second.port = taken.port();
  EXPECT_THROW(OpenTrackSource{second}, IoError);
}

}  // namespace
}  // namespace scanpaint::tracking
