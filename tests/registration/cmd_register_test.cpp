// `scanpaint register`, run as a user would, on files generated from the synthetic case.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "io/mesh_io.h"
#include "registration/registration_file.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "synthetic_case.h"

namespace scanpaint {
namespace {

using test::cli_path;
using test::run;

class CliRegister : public ::testing::Test {
 protected:
  void SetUp() override {
    mesh_ = test::glmark2_bunny_in_metres(test::glmark2_bunny_path());
    case_ = test::make_synthetic_case(mesh_, test::random_rotation(901), 901);
    write_mesh(mesh_, dir_ / "bunny.ply");  // carries "comment units m"
    Mesh no_units = mesh_;
    no_units.units = LengthUnit::unknown;
    write_mesh(no_units, dir_ / "bunny.obj");
    Mesh cloud;
    for (const Vec3d& p : case_.samples_tracker) cloud.positions.push_back(p.cast<float>());
    write_mesh(cloud, dir_ / "samples.ply");
    std::ofstream vertex_pairs(dir_ / "pairs.csv");
    vertex_pairs.precision(10);
    vertex_pairs << "vertex,tx,ty,tz\n";
    for (std::size_t i = 0; i < case_.pairs.size(); ++i) {
      const Vec3d& t = case_.pairs[i].tracker;
      vertex_pairs << case_.pair_vertices[i] << "," << t.x() << "," << t.y() << "," << t.z() << "\n";
    }
    std::ofstream point_pairs(dir_ / "points.csv");
    point_pairs.precision(10);
    point_pairs << "mx,my,mz,tx,ty,tz\n";
    for (const CorrespondencePair& p : case_.pairs) {
      point_pairs << p.mesh.x() << "," << p.mesh.y() << "," << p.mesh.z() << "," << p.tracker.x() << ","
                  << p.tracker.y() << "," << p.tracker.z() << "\n";
    }
  }

  std::string path(const char* name) const { return (dir_ / name).string(); }

  void expect_registered(const std::string& reg, const std::string& method) const {
    const RegistrationRecord r = read_registration(reg);
    EXPECT_EQ(r.method, method);
    const test::RegistrationError e = test::registration_error(case_, r.mesh_from_tracker);
    EXPECT_TRUE(test::within_tolerance(e)) << e.rotation_deg << " deg, " << e.mean_displacement_relative;
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.rms_mm, r.rms * 25.4, 1e-9);
    for (const char* step : {"pairs", "coarse", "icp", "index"}) EXPECT_TRUE(r.timings_ms.count(step)) << step;
    EXPECT_GT(r.timings_ms.at("icp"), 0.0);
    std::ifstream in(reg);
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const char* key :
         {"mesh_from_tracker", "scale", "rms", "inlier_fraction", "iterations", "converged", "method", "timings_ms"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
  }

  test::TempDir dir_;
  Mesh mesh_;
  test::SyntheticCase case_;
};

TEST_F(CliRegister, WithVertexPairs) {
  const auto r = run({cli_path(), "register", "--mesh", path("bunny.obj"), "--samples", path("samples.ply"), "--pairs",
                      path("pairs.csv"), "-o", path("REG.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("pairs+icp"), std::string::npos) << r.out;
  expect_registered(path("REG.json"), "pairs+icp");
  EXPECT_EQ(read_registration(path("REG.json")).tracker_units, LengthUnit::in);
}

TEST_F(CliRegister, WithPointPairsAndUnits) {
  const auto r = run({cli_path(), "register", "--mesh", path("bunny.obj"), "--samples", path("samples.ply"), "--pairs",
                      path("points.csv"), "--tracker-units", "in", "--mesh-units", "m", "-o", path("REG.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_registered(path("REG.json"), "pairs+icp");
  EXPECT_EQ(read_registration(path("REG.json")).mesh_units, LengthUnit::m);
}

TEST_F(CliRegister, WithoutPairsFromTheFileUnits) {
  const auto r = run(
      {cli_path(), "register", "--mesh", path("bunny.ply"), "--samples", path("samples.ply"), "-o", path("REG.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_registered(path("REG.json"), "auto+icp");
  const RegistrationRecord record = read_registration(path("REG.json"));
  ASSERT_TRUE(record.confidence);
  EXPECT_GT(*record.confidence, 0.5);
  EXPECT_GT(record.timings_ms.at("coarse"), 0.0);
}

TEST_F(CliRegister, WithoutPairsOrUnitsSaysWhereTheScaleMustComeFrom) {
  const auto r = run(
      {cli_path(), "register", "--mesh", path("bunny.obj"), "--samples", path("samples.ply"), "-o", path("REG.json")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("scale"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--mesh-units"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("REG.json")));
}

TEST_F(CliRegister, BadPairsFilesNameFileAndLine) {
  {
    std::ofstream bad(dir_ / "bad.csv");
    bad << "vertex,tx,ty,tz\n0,1,2,3\n1,2,three,4\n";
  }
  auto r = run({cli_path(), "register", "--mesh", path("bunny.obj"), "--samples", path("samples.ply"), "--pairs",
                path("bad.csv"), "-o", path("REG.json")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bad.csv: line 3"), std::string::npos) << r.err;
  {
    std::ofstream range(dir_ / "range.csv");
    range << "vertex,tx,ty,tz\n99999999,1,2,3\n";
  }
  r = run({cli_path(), "register", "--mesh", path("bunny.obj"), "--samples", path("samples.ply"), "--pairs",
           path("range.csv"), "-o", path("REG.json")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("range.csv: line 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("out of range"), std::string::npos) << r.err;
  {
    std::ofstream line(dir_ / "collinear.csv");
    line << "mx,my,mz,tx,ty,tz\n0,0,0,0,0,0\n1,1,1,2,2,2\n2,2,2,4,4,4\n3,3,3,6,6,6\n";
  }
  r = run({cli_path(), "register", "--mesh", path("bunny.obj"), "--samples", path("samples.ply"), "--pairs",
           path("collinear.csv"), "-o", path("REG.json")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("collinear.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("collinear"), std::string::npos) << r.err;
  {
    std::ofstream two(dir_ / "two.csv");
    two << "vertex,tx,ty,tz\n0,1,2,3\n1,2,3,4\n";
  }
  r = run({cli_path(), "register", "--mesh", path("bunny.obj"), "--samples", path("samples.ply"), "--pairs",
           path("two.csv"), "-o", path("REG.json")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("at least 3"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("REG.json")));
}

TEST_F(CliRegister, BadArgumentsAndFilesFail) {
  auto r = run({cli_path(), "register", "--mesh", path("missing.obj"), "--samples", path("samples.ply"), "-o",
                path("REG.json")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("missing.obj"), std::string::npos) << r.err;
  r = run({cli_path(), "register", "--mesh", path("bunny.ply"), "--samples", path("samples.ply"), "--tracker-units",
           "furlong", "-o", path("REG.json")});
  EXPECT_NE(r.exit_code, 0);
  r = run({cli_path(), "register", "--mesh", path("bunny.ply"), "--samples", path("samples.ply")});
  EXPECT_NE(r.exit_code, 0) << "-o is required";
  EXPECT_FALSE(std::filesystem::exists(path("REG.json")));
}

}  // namespace
}  // namespace scanpaint
