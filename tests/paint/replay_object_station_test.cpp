// `scanpaint replay` with a sensor fixed to the object: station 2 used when the log holds it,
// --object-station N, --no-object-station, what --stats says, and bad station numbers refused.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "io/mesh_io.h"
#include "live_session.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "tracking/pose_log.h"

namespace scanpaint::paint {
namespace {

class ReplayObjectStation : public ::testing::Test {
 protected:
  void SetUp() override {
    io::write_mesh(scanpaint::test::icosphere(4), dir / "sphere.ply");
    std::ofstream(dir / "BRUSH.json") << R"({"shape": "sphere", "radius": 0.15, "color": [0, 0, 255, 255]})";
  }

  // The session (in mesh coordinates: no registration needed) as POSES.csv, its reference at `station`.
  std::filesystem::path write_session(const std::string& name, live_test::SessionOptions options, int station = 2) {
    options.placement = Similarity{};
    std::vector<tracking::PoseSample> samples = live_test::session(options);
    for (tracking::PoseSample& s : samples)
      if (s.station == 2) s.station = station;
    const std::filesystem::path path = dir / name;
    tracking::write_pose_log(samples, path);
    return path;
  }

  scanpaint::test::RunResult replay(const std::filesystem::path& poses, const std::string& output,
                                    std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{scanpaint::test::cli_path(), "replay", "--mesh", (dir / "sphere.ply").string(),
                                  "--poses", poses.string(), "--brush", (dir / "BRUSH.json").string(),
                                  "-o", (dir / output).string(), "--stats"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return scanpaint::test::run(argv);
  }

  std::vector<Rgba8> colors(const std::string& output) { return io::read_mesh(dir / output).colors; }

  static std::size_t blue_count(const std::vector<Rgba8>& c) {
    return static_cast<std::size_t>(std::count(c.begin(), c.end(), Rgba8{0, 0, 255, 255}));
  }

  scanpaint::test::TempDir dir;
};

live_test::SessionOptions replay_moving() {
  live_test::SessionOptions o;
  o.object_moves = true;
  return o;
}

TEST_F(ReplayObjectStation, AMovingObjectReplaysBitForBitAsAStillOne) {
  const auto still = write_session("STILL.csv", {});
  const auto moving = write_session("MOVING.csv", replay_moving());
  const auto a = replay(still, "still.ply");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = replay(moving, "moving.ply");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(b.err.find("station 2"), std::string::npos) << b.err;  // said when chosen automatically
  const nlohmann::json stats = nlohmann::json::parse(b.out);
  EXPECT_EQ(stats["object_station"], 2);
  EXPECT_EQ(stats["paused_samples"], 0);
  EXPECT_EQ(stats["samples"], live_test::stylus_path().size());  // the stylus's, not the reference's
  EXPECT_EQ(stats["pressed_samples"], 50);
  EXPECT_EQ(stats["strokes"], 2);
  const std::vector<Rgba8> at_rest = colors("still.ply");
  EXPECT_GT(blue_count(at_rest), 100u);
  EXPECT_EQ(colors("moving.ply"), at_rest);

  // --no-object-station: the stylus as the tracker reported it, which the moving object carried elsewhere.
  const auto c = replay(moving, "raw.ply", {"--no-object-station"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_TRUE(nlohmann::json::parse(c.out)["object_station"].is_null());
  const std::vector<Rgba8> raw = colors("raw.ply");
  std::size_t differ = 0;
  for (std::size_t v = 0; v < raw.size(); ++v) differ += !(raw[v] == at_rest[v]);
  EXPECT_GT(differ, 50u);
}

TEST_F(ReplayObjectStation, ObjectStationChoosesAnotherStation) {
  const auto still = write_session("STILL.csv", {});
  const auto moving = write_session("MOVING3.csv", replay_moving(), 3);
  ASSERT_EQ(replay(still, "still.ply").exit_code, 0);
  // Station 3 is not taken by itself: the log is painted as reported.
  const auto automatic = replay(moving, "auto.ply");
  ASSERT_EQ(automatic.exit_code, 0) << automatic.err;
  EXPECT_TRUE(nlohmann::json::parse(automatic.out)["object_station"].is_null());
  EXPECT_NE(colors("auto.ply"), colors("still.ply"));
  const auto chosen = replay(moving, "three.ply", {"--object-station", "3"});
  ASSERT_EQ(chosen.exit_code, 0) << chosen.err;
  EXPECT_EQ(nlohmann::json::parse(chosen.out)["object_station"], 3);
  EXPECT_EQ(colors("three.ply"), colors("still.ply"));
}

TEST_F(ReplayObjectStation, WithoutAnObjectStationNothingChanges) {
  live_test::SessionOptions bare;
  bare.with_reference = false;
  const auto poses = write_session("BARE.csv", bare);
  const auto r = replay(poses, "bare.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const nlohmann::json stats = nlohmann::json::parse(r.out);
  EXPECT_TRUE(stats["object_station"].is_null());
  EXPECT_EQ(stats["paused_samples"], 0);
  EXPECT_EQ(stats["strokes"], 2);
  // The same strokes as the still object's through its sensor.
  ASSERT_EQ(replay(write_session("STILL.csv", {}), "still.ply").exit_code, 0);
  EXPECT_EQ(colors("bare.ply"), colors("still.ply"));
}

TEST_F(ReplayObjectStation, AStaleReferencePausesAndStatsCountIt) {
  live_test::SessionOptions gap = replay_moving();
  gap.reference_gap = std::pair{5, 40};  // 0.35 s without the object's sensor, beyond the 0.1 s allowed
  const auto poses = write_session("GAP.csv", gap);
  const auto r = replay(poses, "gap.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json stats = nlohmann::json::parse(r.out);
  // Cycles 15..39 find the newest reference (cycle 4's) more than 0.1 s old.
  EXPECT_EQ(stats["paused_samples"], 25);
  EXPECT_EQ(stats["object_station"], 2);
}

TEST_F(ReplayObjectStation, BadStationsAreRefusedWithAClearError) {
  const auto poses = write_session("MOVING.csv", replay_moving());
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases{
      {{"--object-station", "0"}, "--object-station"},
      {{"--object-station", "65"}, "--object-station"},
      {{"--object-station", "-1"}, "--object-station"},
      {{"--object-station", "two"}, "--object-station"},
      {{"--object-station", "1"}, "stylus"},
      {{"--object-station", "3", "--station", "3"}, "stylus"},
      {{"--object-station", "4"}, "holds no sample of station 4"},
      {{"--object-station", "2", "--no-object-station"}, "--no-object-station"},
  };
  for (const Case& c : cases) {
    std::string joined;
    for (const std::string& a : c.args) joined += a + " ";
    const auto r = replay(poses, "out.ply", c.args);
    EXPECT_EQ(r.exit_code, 1) << joined;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << joined << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.ply")) << joined;
  }
}

}  // namespace
}  // namespace scanpaint::paint
