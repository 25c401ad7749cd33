// `scanpaint register`, run as a user would, on files generated from the synthetic case.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/sampling.h"
#include "io/mesh_io.h"
#include "registration/registration_file.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "synthetic_case.h"

namespace scanpaint::registration {
namespace {

using test::cli_path;
using test::run;

class CliRegister : public ::testing::Test {
 protected:
  void SetUp() override {
    mesh_ = test::glmark2_bunny_in_metres(test::glmark2_bunny_path());
    case_ = test::make_synthetic_case(mesh_, test::random_rotation(901), 901);
    io::write_mesh(mesh_, dir_ / "bunny.ply");  // carries "comment units m"
    Mesh no_units = mesh_;
    no_units.units = LengthUnit::unknown;
    io::write_mesh(no_units, dir_ / "bunny.obj");
    Mesh cloud;
    for (const Vec3d& p : case_.samples_tracker) cloud.positions.push_back(p.cast<float>());
    io::write_mesh(cloud, dir_ / "samples.ply");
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

// A cylinder has no one orientation: without pairs the command refuses, says why and what to do, and
// writes nothing; --accept-ambiguous writes the best guess, marked ambiguous with its confidence.
TEST_F(CliRegister, SymmetricObjectIsRefusedUnlessAccepted) {
  io::write_mesh(test::closed_cylinder(96, 24, 0.05f, 0.15f), dir_ / "cylinder.ply");
  const Mesh cylinder = test::closed_cylinder(96, 24, 0.05f, 0.15f);
  Similarity tracker_from_mesh;
  tracker_from_mesh.scale = 1.0 / 0.0254;
  tracker_from_mesh.rotation = test::random_rotation(61);
  tracker_from_mesh.translation = Vec3d(10, 5, -20);
  Mesh cloud;
  for (const SurfacePoint& p : sample_surface(cylinder, 2000, 62))
    cloud.positions.push_back(tracker_from_mesh.apply(p.position).cast<float>());
  io::write_mesh(cloud, dir_ / "cylinder_samples.ply");
  const auto refused = run({cli_path(), "register", "--mesh", path("cylinder.ply"), "--samples",
                            path("cylinder_samples.ply"), "-o", path("CYL.json")});
  EXPECT_NE(refused.exit_code, 0) << refused.out;
  EXPECT_NE(refused.err.find("ambiguous"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("pairs"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--accept-ambiguous"), std::string::npos) << refused.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "CYL.json"));

  const auto accepted = run({cli_path(), "register", "--mesh", path("cylinder.ply"), "--samples",
                             path("cylinder_samples.ply"), "--accept-ambiguous", "-o", path("CYL.json")});
  ASSERT_EQ(accepted.exit_code, 0) << accepted.err;
  const RegistrationRecord r = read_registration(path("CYL.json"));
  EXPECT_TRUE(r.ambiguous);
  ASSERT_TRUE(r.confidence);
  EXPECT_LT(*r.confidence, 0.5);
}

// A tracker glitch among the samples: left out, counted in REG.json, and the registration is right.
TEST_F(CliRegister, WildSampleIsLeftOutAndCounted) {
  Mesh cloud;
  for (const Vec3d& p : case_.samples_tracker) cloud.positions.push_back(p.cast<float>());
  cloud.positions.insert(cloud.positions.begin() + 1000, Vec3f(1e30f, -1e30f, 1e30f));
  io::write_mesh(cloud, dir_ / "wild.ply");
  const auto r = run({cli_path(), "register", "--mesh", path("bunny.ply"), "--samples", path("wild.ply"), "--pairs",
                      path("pairs.csv"), "-o", path("WILD.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("far from every other"), std::string::npos) << r.err;
  const RegistrationRecord reg = read_registration(path("WILD.json"));
  EXPECT_EQ(reg.rejected_samples, 1u);
  EXPECT_TRUE(test::within_tolerance(test::registration_error(case_, reg.mesh_from_tracker)));
}

// Samples of one straight stroke: an error naming the problem, and no REG.json.
TEST_F(CliRegister, CollinearSamplesAreAnError) {
  Mesh cloud;
  for (int i = 0; i < 100; ++i) cloud.positions.push_back(Vec3f(1, 2, 3) + 0.05f * static_cast<float>(i) * Vec3f(1, 0, 0));
  io::write_mesh(cloud, dir_ / "line.ply");
  const auto r = run({cli_path(), "register", "--mesh", path("bunny.ply"), "--samples", path("line.ply"), "-o",
                      path("LINE.json")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("on a line"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "LINE.json"));
}

}  // namespace
}  // namespace scanpaint::registration
