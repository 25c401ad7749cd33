// The command line itself, run as a user would: exit statuses of usage errors, and messages that name the
// option or the file and line at fault.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/mesh_io.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

using ::testing::HasSubstr;
using test::cli_path;
using test::run;

// The README's rule: every error, a usage error included, exits 1; --help and --version exit 0.
TEST(CliExitCodes, UsageErrorsExitOne) {
  test::TempDir dir;
  io::write_mesh(test::tetrahedron(), dir / "t.ply");
  const std::string mesh = (dir / "t.ply").string();

  const auto unknown_option = run({cli_path(), "info", mesh, "--no-such-option"});
  EXPECT_EQ(unknown_option.exit_code, 1) << unknown_option.err;
  EXPECT_THAT(unknown_option.err, HasSubstr("--no-such-option"));

  const auto missing_required = run({cli_path(), "convert", mesh});
  EXPECT_EQ(missing_required.exit_code, 1) << missing_required.err;
  EXPECT_THAT(missing_required.err, HasSubstr("OUT"));

  const auto bad_value = run({cli_path(), "convert", mesh, (dir / "o.ply").string(), "--subdivide", "many"});
  EXPECT_EQ(bad_value.exit_code, 1) << bad_value.err;
  EXPECT_THAT(bad_value.err, HasSubstr("--subdivide"));
  EXPECT_FALSE(std::filesystem::exists(dir / "o.ply"));

  const auto unknown_subcommand = run({cli_path(), "paintt", mesh});
  EXPECT_EQ(unknown_subcommand.exit_code, 1) << unknown_subcommand.err;
  EXPECT_THAT(unknown_subcommand.err, HasSubstr("unknown command 'paintt'"));
  EXPECT_THAT(unknown_subcommand.err, HasSubstr("convert"));

  const auto no_subcommand = run({cli_path()});
  EXPECT_EQ(no_subcommand.exit_code, 1) << no_subcommand.err;
}

TEST(CliExitCodes, HelpAndVersionExitZero) {
  const auto help = run({cli_path(), "--help"});
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_THAT(help.out, HasSubstr("convert"));
  const auto sub_help = run({cli_path(), "convert", "--help"});
  EXPECT_EQ(sub_help.exit_code, 0) << sub_help.err;
  EXPECT_THAT(sub_help.out, HasSubstr("--subdivide"));
  const auto version = run({cli_path(), "--version"});
  EXPECT_EQ(version.exit_code, 0) << version.err;
  EXPECT_THAT(version.out, HasSubstr("scanpaint"));
}

// A tip of 1e300 is finite as a double but not as the brush's float: the message used to be "invalid input:
// brush pose: tip is not finite", with no file or line. The same for a registration that overflows it.
class ReplayTipMessages : public ::testing::Test {
 protected:
  void SetUp() override {
    io::write_mesh(test::tetrahedron(), dir / "t.ply");
    std::ofstream(dir / "brush.json") << R"({"radius": 0.5})";
  }
  void write_poses(const std::string& far_row) {
    std::ofstream(dir / "poses.csv") << "t,x,y,z,qw,qx,qy,qz,pressed\n"
                                        "0,0,0,0.5,1,0,0,0,1\n"
                                        "\n"
                                        << far_row << "\n"
                                        "0.2,0,0,0.5,1,0,0,0,0\n";
  }
  test::RunResult replay(std::vector<std::string> extra) {
    std::vector<std::string> argv = {cli_path(),      "replay", "--mesh", (dir / "t.ply").string(), "--poses",
                                     (dir / "poses.csv").string(), "--brush", (dir / "brush.json").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run(argv);
  }
  test::TempDir dir;
};

TEST_F(ReplayTipMessages, TipBeyondFloatNamesTheFileAndLine) {
  write_poses("0.1,1e300,0,0,1,0,0,0,1");
  const auto r = replay({"-o", (dir / "out.ply").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("poses.csv: line 4:"));
  EXPECT_THAT(r.err, HasSubstr("single precision"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));

  const auto project = replay({"--project", (dir / "p.scanpaint").string()});
  EXPECT_EQ(project.exit_code, 1) << project.err;
  EXPECT_THAT(project.err, HasSubstr("poses.csv: line 4:"));
  EXPECT_FALSE(std::filesystem::exists(dir / "p.scanpaint"));
}

TEST_F(ReplayTipMessages, RegistrationThatOverflowsNamesTheFileAndLine) {
  write_poses("0.1,1e10,0,0,1,0,0,0,1");
  std::ofstream(dir / "reg.json") << R"({"mesh_from_tracker": [[1e30, 0, 0, 0], [0, 1e30, 0, 0], [0, 0, 1e30, 0],
                                                              [0, 0, 0, 1]],
                                       "rms": 0, "inlier_fraction": 1, "iterations": 0, "converged": true,
                                       "method": "pairs"})";
  // Line 2 (0, 0, 0.5) maps to 5e29: still a float. Line 4 (1e10) maps to 1e40: not.
  const auto r = replay({"--registration", (dir / "reg.json").string(), "-o", (dir / "out.ply").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("poses.csv: line 4:"));
  EXPECT_THAT(r.err, HasSubstr("reg.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
}

}  // namespace
}  // namespace scanpaint
