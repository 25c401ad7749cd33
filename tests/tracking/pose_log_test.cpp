// POSES.csv: exact round trips, the optional station column, the recorder's atomic commit, and errors that
// name the file and line.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/errors.h"
#include "support/temp_dir.h"
#include "tracking/pose_log.h"

namespace scanpaint::tracking {
namespace {

using ::testing::HasSubstr;

std::vector<PoseSample> random_samples(std::size_t n, std::uint32_t seed, bool stations) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 10.0);
  std::vector<PoseSample> out;
  double t = 0.25;
  for (std::size_t i = 0; i < n; ++i) {
    PoseSample s;
    t += std::abs(g(rng)) * 1e-3;
    s.t_s = t;
    s.position = {g(rng), g(rng), g(rng)};
    s.orientation = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
    s.pressed = (i % 3) == 0;
    s.station = stations ? 1 + static_cast<int>(i % 2) : 1;
    out.push_back(s);
  }
  return out;
}

void expect_same(const std::vector<PoseSample>& a, const std::vector<PoseSample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_s, b[i].t_s) << i;
    EXPECT_EQ(a[i].position, b[i].position) << i;
    // The written quaternion is normalized; a unit input comes back to the last bit or within 1 ulp-ish.
    EXPECT_NEAR(a[i].orientation.angularDistance(b[i].orientation), 0.0, 1e-12) << i;
    EXPECT_EQ(a[i].pressed, b[i].pressed) << i;
    EXPECT_EQ(a[i].station, b[i].station) << i;
    EXPECT_EQ(a[i].force, b[i].force) << i;
  }
}

std::string error_of(std::string_view text) {
  try {
    parse_pose_log(text, "poses.csv");
  } catch (const IoError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PoseLog, ParsesTheDocumentedExample) {
  const auto samples = parse_pose_log(
      "t,x,y,z,qw,qx,qy,qz,pressed\n0.008333,12.5,-3.25,4.1,1,0,0,0,0\n0.016667,12.5,-3.25,4.0,0,1,0,0,1\n",
      "poses.csv");
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_DOUBLE_EQ(samples[0].t_s, 0.008333);
  EXPECT_EQ(samples[0].position, Eigen::Vector3d(12.5, -3.25, 4.1));
  EXPECT_FALSE(samples[0].pressed);
  EXPECT_EQ(samples[0].station, 1);
  EXPECT_TRUE(samples[1].pressed);
  // qx = 1: a half turn about X leaves the stylus direction (+X) alone and flips Y.
  EXPECT_TRUE((samples[1].orientation * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitY()));
}

TEST(PoseLog, RoundTripsExactlyWithAndWithoutStations) {
  scanpaint::test::TempDir dir;
  for (bool stations : {false, true}) {
    const auto samples = random_samples(500, stations ? 7u : 3u, stations);
    write_pose_log(samples, dir / "poses.csv");
    expect_same(read_pose_log(dir / "poses.csv"), samples);
    std::ifstream in(dir / "poses.csv");
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, stations ? "t,x,y,z,qw,qx,qy,qz,pressed,station" : "t,x,y,z,qw,qx,qy,qz,pressed");
  }
}

TEST(PoseLog, TheForceColumnRoundTripsExactlyWithAndWithoutStations) {
  scanpaint::test::TempDir dir;
  for (bool stations : {false, true}) {
    auto samples = random_samples(300, stations ? 5u : 9u, stations);
    std::mt19937 rng(stations ? 1u : 2u);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (std::size_t i = 0; i < samples.size(); ++i) samples[i].force = i % 7 == 0 ? 0.0f : i % 5 == 0 ? 1.0f : unit(rng);
    write_pose_log(samples, dir / "poses.csv");
    expect_same(read_pose_log(dir / "poses.csv"), samples);
    std::ifstream in(dir / "poses.csv");
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header, stations ? "t,x,y,z,qw,qx,qy,qz,pressed,station,force" : "t,x,y,z,qw,qx,qy,qz,pressed,force");
  }
  // Written by hand: force alone, and after the station.
  auto samples = parse_pose_log("t,x,y,z,qw,qx,qy,qz,pressed,force\n0,1,2,3,1,0,0,0,1,0.25\n", "p.csv");
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].force, 0.25f);
  EXPECT_EQ(samples[0].station, 1);
  samples = parse_pose_log("t,x,y,z,qw,qx,qy,qz,pressed,station,force\n0,1,2,3,1,0,0,0,1,2,1\n", "p.csv");
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].force, 1.0f);
  EXPECT_EQ(samples[0].station, 2);
  // No force anywhere: no column (older readers keep working), unless asked for.
  samples = random_samples(3, 4, false);
  EXPECT_EQ(format_pose_log(samples).substr(0, 28), "t,x,y,z,qw,qx,qy,qz,pressed\n");
  EXPECT_EQ(format_pose_log(samples, {StationColumn::automatic, OptionalColumn::always}).substr(0, 34),
            "t,x,y,z,qw,qx,qy,qz,pressed,force\n");
}

TEST(PoseLog, RejectsBadForcesAndColumnOrders) {
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,force\n0,1,2,3,1,0,0,0,0,1.5\n"),
              HasSubstr("line 2: column force: '1.5' is not a number from 0 to 1"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,force\n0,1,2,3,1,0,0,0,0,-0.1\n"), HasSubstr("column force"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,force\n0,1,2,3,1,0,0,0,0,nan\n"), HasSubstr("column force"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,force\n0,1,2,3,1,0,0,0,0,\n"), HasSubstr("column force"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,force,station\n"), HasSubstr("line 1: bad header"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,force,force\n"), HasSubstr("line 1: bad header"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,pressure\n"), HasSubstr("column 10 is 'pressure'"));
  auto samples = random_samples(3, 1, false);
  samples[1].force = 0.5f;
  EXPECT_THROW(format_pose_log(samples, {StationColumn::automatic, OptionalColumn::never}), InvalidInput);
  samples[1].force = std::nanf("");
  EXPECT_THROW(format_pose_log(samples), InvalidInput);
  samples[1].force = 2.0f;
  EXPECT_THROW(format_pose_log(samples), InvalidInput);
  scanpaint::test::TempDir dir;
  PoseLogRecorder without(dir / "a.csv");
  samples[1].force = 0.5f;
  EXPECT_THROW(without.append(samples[1]), InvalidInput);
  PoseLogRecorder with(dir / "b.csv", false, OptionalColumn::always);
  with.append(samples[0]);
  with.append(samples[1]);
  with.commit();
  const auto back = read_pose_log(dir / "b.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].force, 0.5f);
  EXPECT_NE(back[0].status & pose_status::kForce, 0u) << "a force column is a reading";
  // automatic: the first sample decides; a source without force readings gets no column.
  samples = random_samples(3, 2, false);
  PoseLogRecorder plain(dir / "c.csv", false, OptionalColumn::automatic);
  for (const auto& s : samples) plain.append(s);
  plain.commit();
  EXPECT_EQ(read_pose_log(dir / "c.csv")[0].status & pose_status::kForce, 0u);
  for (auto& s : samples) s.status |= pose_status::kForce;
  samples[0].force = 0.0f;
  PoseLogRecorder sensed(dir / "d.csv", false, OptionalColumn::automatic);
  for (const auto& s : samples) sensed.append(s);
  sensed.commit();
  const auto d = read_pose_log(dir / "d.csv");
  ASSERT_EQ(d.size(), 3u);
  EXPECT_NE(d[0].status & pose_status::kForce, 0u);
  EXPECT_EQ(d[0].force, 0.0f);
}

TEST(PoseLog, AcceptsCrLfBlankLinesAndNearUnitQuaternions) {
  const auto samples = parse_pose_log(
      "t,x,y,z,qw,qx,qy,qz,pressed\r\n0,1,2,3,0.7071,0.7071,0,0,1\r\n\r\n1, 1, 2, 3, 1, 0, 0, 0, 0\r\n", "p.csv");
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_NEAR(samples[0].orientation.norm(), 1.0, 1e-15);
}

TEST(PoseLog, ReportsTheLineOfEachSample) {
  const std::string text = "t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,1,0,0,0,0\n\n\n0.1,1,2,3,1,0,0,0,1\r\n0.2,1,2,3,1,0,0,0,1";
  std::vector<std::uint64_t> lines = {99};
  const auto samples = parse_pose_log(text, "p.csv", &lines);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(lines, (std::vector<std::uint64_t>{2, 5, 6}));
}

TEST(PoseLog, RejectsBadInputNamingFileAndLine) {
  EXPECT_THAT(error_of(""), HasSubstr("poses.csv: line 1: bad header"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz\n"), HasSubstr("line 1: bad header"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,buttons\n"), HasSubstr("column 9"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,1,0,0,0\n"), HasSubstr("line 2: 8 columns, expected 9"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,1,0,0,0,0\n1,nan,2,3,1,0,0,0,0\n"),
              HasSubstr("line 3: column x: 'nan' is not finite"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,abc,1,0,0,0,0\n"), HasSubstr("line 2: column z"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,1,0.1,0,0,0\n"), HasSubstr("line 2: quaternion"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,0,0,0,0,0\n"), HasSubstr("norm 0"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,1,0,0,0,2\n"), HasSubstr("line 2: column pressed"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed\n1,1,2,3,1,0,0,0,0\n0.5,1,2,3,1,0,0,0,0\n"),
              HasSubstr("line 3: time goes backwards"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,station\n0,1,2,3,1,0,0,0,0,0\n"), HasSubstr("column station"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz,pressed,station\n0,1,2,3,1,0,0,0,0\n"), HasSubstr("9 columns, expected 10"));
}

TEST(PoseLog, MissingFileIsAnIoError) {
  scanpaint::test::TempDir dir;
  EXPECT_THROW(read_pose_log(dir / "absent.csv"), IoError);
}

TEST(PoseLog, WriterRefusesWhatTheReaderWouldReject) {
  auto samples = random_samples(3, 1, false);
  samples[1].position.x() = std::nan("");
  EXPECT_THROW(format_pose_log(samples), InvalidInput);
  samples = random_samples(3, 1, false);
  std::swap(samples[0], samples[2]);
  EXPECT_THROW(format_pose_log(samples), InvalidInput);
  samples = random_samples(3, 1, true);
  EXPECT_THROW(format_pose_log(samples, {StationColumn::never}), InvalidInput);
}

TEST(PoseLogRecorder, AppearsOnlyOnCommitAndMatchesTheBatchWriter) {
  scanpaint::test::TempDir dir;
  const auto samples = random_samples(200, 11, true);
  {
    PoseLogRecorder abandoned(dir / "abandoned.csv", true);
    for (const auto& s : samples) abandoned.append(s);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "abandoned.csv"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 0) << "temporary file left behind";

  PoseLogRecorder recorder(dir / "live.csv", true);
  for (const auto& s : samples) recorder.append(s);
  EXPECT_FALSE(std::filesystem::exists(dir / "live.csv"));
  recorder.commit();
  EXPECT_EQ(recorder.count(), samples.size());
  expect_same(read_pose_log(dir / "live.csv"), samples);
}

TEST(PoseLogRecorder, RejectsOtherStationsWithoutTheColumnAndTimeGoingBack) {
  scanpaint::test::TempDir dir;
  PoseLogRecorder recorder(dir / "p.csv");
  PoseSample s;
  s.t_s = 1;
  recorder.append(s);
  s.station = 2;
  EXPECT_THROW(recorder.append(s), InvalidInput);
  s.station = 1;
  s.t_s = 0.5;
  EXPECT_THROW(recorder.append(s), InvalidInput);
  EXPECT_EQ(recorder.count(), 1u);
}

}  // namespace
}  // namespace scanpaint::tracking
