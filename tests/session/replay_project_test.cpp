// `scanpaint replay --project`: makes the project from --mesh, saves it at the end, recovers or sets aside
// an interrupted run's journal on the next run, and refuses bad input before writing anything.
#include <gtest/gtest.h>

#include "io/mesh_io.h"
#include "paint/brush_file.h"
#include "scripted_painting.h"
#include "session/session.h"
#include "session_test_support.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "tracking/pose_log.h"

#ifdef SCANPAINT_CLI_PATH
namespace scanpaint::session {
namespace {

class ReplayProject : public ::testing::Test {
 protected:
  void SetUp() override {
    io::write_mesh(test::script_mesh(), dir_ / "ball.ply");
    test::write_bytes(dir_ / "brush.json", paint::brush_to_json(test::script_brush(1)));
    std::vector<tracking::PoseSample> samples;
    for (int i = 0; i < 30; ++i) {
      const paint::BrushPose pose = test::script_pose(i);
      tracking::PoseSample s;
      s.t_s = 0.01 * i;
      s.position = pose.tip.cast<double>();
      s.orientation = pose.orientation.cast<double>();
      s.pressed = i % 10 != 9;
      samples.push_back(s);
    }
    tracking::write_pose_log(samples, dir_ / "poses.csv");
  }
  scanpaint::test::RunResult replay(std::vector<std::string> extra) {
    std::vector<std::string> args = {scanpaint::test::cli_path(), "replay", "--project", project().string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return scanpaint::test::run(args);
  }
  std::vector<std::string> paint_args() const {
    return {"--poses", (dir_ / "poses.csv").string(), "--brush", (dir_ / "brush.json").string()};
  }
  std::filesystem::path project() const { return dir_ / "ball.scanpaint"; }
  scanpaint::test::TempDir dir_;
};

TEST_F(ReplayProject, MakesSavesAndSetsAsideAnInterruptedRun) {
  auto args = paint_args();
  args.insert(args.end(), {"--mesh", (dir_ / "ball.ply").string(), "-o", (dir_ / "out.ply").string()});
  auto r = replay(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("new project"), std::string::npos) << r.out;
  const Mesh painted = load_project(project()).mesh;
  EXPECT_NE(painted.colors, io::read_mesh(dir_ / "ball.ply").colors);
  EXPECT_EQ(io::read_mesh(dir_ / "out.ply").colors, painted.colors);
  EXPECT_EQ(inspect_journal(project())->change_records, 0u);

  r = replay({"--recover"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("nothing to recover"), std::string::npos) << r.out;

  // An interrupted session leaves changes in the journal; --discard sets them aside and paints on the saved
  // state, which then holds the log painted twice.
  {
    Session interrupted(project());
    for (int i = 0; i < 5; ++i) interrupted.paint(test::script_pose(100 + i));
  }
  args = paint_args();
  args.push_back("--discard");
  r = replay(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("discarded"), std::string::npos) << r.out;
  EXPECT_EQ(test::files_starting_with(dir_.path(), "ball.scanpaint.journal.set-aside-").size(), 1u);
  EXPECT_NE(load_project(project()).mesh.colors, painted.colors);
}

TEST_F(ReplayProject, BadInputWritesNoProject) {
  auto args = paint_args();
  args.insert(args.end(), {"--mesh", (dir_ / "ball.ply").string()});
  args[3] = (dir_ / "missing.json").string();  // the brush
  auto r = replay(args);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("missing.json"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(project()));

  r = replay(paint_args());  // no project and no --mesh to make it from
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--mesh"), std::string::npos) << r.err;
  r = replay({"--recover"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no such project"), std::string::npos) << r.err;
  r = scanpaint::test::run({scanpaint::test::cli_path(), "replay", "--recover"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--project"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(project()));
}

}  // namespace
}  // namespace scanpaint::session
#endif
