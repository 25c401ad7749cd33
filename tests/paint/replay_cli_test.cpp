// `scanpaint replay` end to end: a recorded session painted onto a mesh, checked against brute force.

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/mesh_io.h"
#include "paint_fixtures.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

using test::Vec3d;

struct Sample {
  Vec3d tip;        // mesh frame
  Vec3d direction;  // mesh frame
  bool pressed;
};

// Two strokes over the unit sphere, the stylus pointing at the centre, with unpressed samples around them.
std::vector<Sample> session() {
  std::vector<Sample> out;
  const auto at = [](double a, double b) {
    return Vec3d(std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b));
  };
  for (int i = 0; i < 3; ++i) out.push_back({1.3 * at(0, 0), -at(0, 0), false});
  for (int i = 0; i < 10; ++i) out.push_back({1.02 * at(0.06 * i, 0.1), -at(0.06 * i, 0.1), true});
  for (int i = 0; i < 2; ++i) out.push_back({1.3 * at(1, 1), -at(1, 1), false});
  for (int i = 0; i < 5; ++i) out.push_back({1.05 * at(2.0, -0.4 + 0.35 * i), -at(2.0, -0.4 + 0.35 * i), true});
  out.push_back({1.3 * at(0, 0), -at(0, 0), false});
  return out;
}

// mesh_from_tracker: scale 2, a rotation, a translation.
struct Placement {
  double scale = 2.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized()));
  Vec3d translation = Vec3d(0.5, -1.0, 2.0);
};

void write_poses(const std::filesystem::path& path, const std::vector<Sample>& samples, const Placement* placement) {
  std::ofstream out(path);
  out << "t,x,y,z,qw,qx,qy,qz,pressed\n";
  for (std::size_t i = 0; i < samples.size(); ++i) {
    Vec3d tip = samples[i].tip, direction = samples[i].direction;
    if (placement) {
      tip = placement->rotation.conjugate() * (tip - placement->translation) / placement->scale;
      direction = placement->rotation.conjugate() * direction;
    }
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Vec3d::UnitX(), direction);
    char line[256];
    std::snprintf(line, sizeof line, "%.6f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d\n",
                  0.01 * static_cast<double>(i), tip.x(), tip.y(), tip.z(), q.w(), q.x(), q.y(), q.z(),
                  samples[i].pressed ? 1 : 0);
    out << line;
  }
}

void write_registration(const std::filesystem::path& path, const Placement& p) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = p.scale * p.rotation.toRotationMatrix();
  m.topRightCorner<3, 1>() = p.translation;
  nlohmann::json j;
  j["mesh_from_tracker"] = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) j["mesh_from_tracker"].push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  j["rms"] = 0.0;
  j["inlier_fraction"] = 1.0;
  j["iterations"] = 0;
  j["converged"] = true;
  j["method"] = "pairs";
  std::ofstream(path) << j.dump(2);
}

// Brute force: painted when inside a stroke's capsules and facing the (constant per segment... here
// per-sample) direction of the nearer end, for a slowly turning stylus; ambiguous vertices are -1.
std::vector<int> brute_force(const Mesh& mesh, const std::vector<Sample>& samples, double radius) {
  std::vector<int> out(mesh.vertex_count(), 0);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Vec3d p = test::to_d(mesh.positions[v]), n = test::to_d(mesh.normals[v]);
    bool painted = false, ambiguous = false;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!samples[i].pressed) continue;
      const bool first = i == 0 || !samples[i - 1].pressed;
      const Sample& a = first ? samples[i] : samples[i - 1];
      double s = 0;
      const double d = test::segment_distance(p, a.tip, samples[i].tip, &s);
      if (std::abs(d - radius) < 1e-4) ambiguous = true;
      if (d > radius) continue;
      const Eigen::Quaterniond qa = Eigen::Quaterniond::FromTwoVectors(Vec3d::UnitX(), a.direction);
      const Eigen::Quaterniond qb = Eigen::Quaterniond::FromTwoVectors(Vec3d::UnitX(), samples[i].direction);
      const double dot = n.dot(qa.slerp(s, qb) * Vec3d::UnitX());
      if (std::abs(dot) < 1e-3) ambiguous = true;
      painted = painted || dot < 0;
    }
    out[v] = ambiguous ? -1 : painted ? 1 : 0;
  }
  return out;
}

class ReplayCli : public ::testing::Test {
 protected:
  void SetUp() override {
    input = scanpaint::test::icosphere(4);
    io::write_mesh(input, dir / "sphere.ply");
    std::ofstream(dir / "BRUSH.json") << R"({"shape": "sphere", "radius": 0.15, "color": [0, 0, 255, 255]})";
    compute_vertex_normals(input);  // what the canvas does for a mesh without normals
  }

  void expect_painted_as_brute_force(const std::filesystem::path& output) {
    const Mesh out = io::read_mesh(output);
    ASSERT_EQ(out.vertex_count(), input.vertex_count());
    ASSERT_EQ(out.positions, input.positions);  // same vertices, same order
    ASSERT_EQ(out.triangles, input.triangles);
    EXPECT_FALSE(out.has_normals());  // the input had none
    ASSERT_TRUE(out.has_colors());
    const std::vector<int> truth = brute_force(input, session(), 0.15);
    std::size_t painted = 0, mismatches = 0;
    for (std::size_t v = 0; v < truth.size(); ++v) {
      const bool blue = out.colors[v] == Rgba8{0, 0, 255, 255};
      EXPECT_TRUE(blue || (out.colors[v] == Rgba8{255, 255, 255, 255}));
      painted += blue;
      if (truth[v] >= 0 && blue != (truth[v] == 1)) ++mismatches;
    }
    EXPECT_EQ(mismatches, 0u);
    EXPECT_GT(painted, 100u);
    painted_count = painted;
  }

  scanpaint::test::TempDir dir;
  Mesh input;
  std::size_t painted_count = 0;
};

TEST_F(ReplayCli, PaintsTheRecordedStrokes) {
  write_poses(dir / "POSES.csv", session(), nullptr);
  const auto r = scanpaint::test::run({scanpaint::test::cli_path(), "replay", "--mesh", (dir / "sphere.ply").string(),
                                       "--poses", (dir / "POSES.csv").string(), "--brush",
                                       (dir / "BRUSH.json").string(), "-o", (dir / "out.ply").string(), "--stats"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_painted_as_brute_force(dir / "out.ply");
  const nlohmann::json stats = nlohmann::json::parse(r.out);
  EXPECT_EQ(stats["samples"], 21);
  EXPECT_EQ(stats["pressed_samples"], 15);
  EXPECT_EQ(stats["strokes"], 2);
  EXPECT_EQ(stats["vertices_painted"].get<std::size_t>(), painted_count);
  EXPECT_GE(stats["paint_ms_median"].get<double>(), 0.0);
  EXPECT_GE(stats["paint_ms_p99"].get<double>(), stats["paint_ms_median"].get<double>());
}

TEST_F(ReplayCli, MapsTrackerPosesThroughTheRegistration) {
  const Placement placement;
  write_poses(dir / "POSES.csv", session(), &placement);
  write_registration(dir / "REG.json", placement);
  const auto r =
      scanpaint::test::run({scanpaint::test::cli_path(), "replay", "--mesh", (dir / "sphere.ply").string(), "--poses",
                            (dir / "POSES.csv").string(), "--registration", (dir / "REG.json").string(), "--brush",
                            (dir / "BRUSH.json").string(), "-o", (dir / "out.glb").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());  // no --stats
  expect_painted_as_brute_force(dir / "out.glb");
}

TEST_F(ReplayCli, BadInputFailsWithAMessageAndNoOutput) {
  write_poses(dir / "POSES.csv", session(), nullptr);
  std::ofstream(dir / "BAD.json") << R"({"radius": 0.1, "colour": [1, 2, 3]})";
  const auto base = [&](const std::string& brush, const std::string& out) {
    return std::vector<std::string>{scanpaint::test::cli_path(),
                                    "replay",
                                    "--mesh",
                                    (dir / "sphere.ply").string(),
                                    "--poses",
                                    (dir / "POSES.csv").string(),
                                    "--brush",
                                    brush,
                                    "-o",
                                    out};
  };
  auto r = scanpaint::test::run(base((dir / "BAD.json").string(), (dir / "out.ply").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("colour"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));

  r = scanpaint::test::run(base((dir / "BRUSH.json").string(), (dir / "out.obj").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("PLY or GLB"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.obj"));

  std::ofstream(dir / "POSES.csv") << "t,x,y,z,qw,qx,qy,qz,pressed\n0,1,2,3,1,0,0,0,2\n";
  r = scanpaint::test::run(base((dir / "BRUSH.json").string(), (dir / "out.ply").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("POSES.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
}

// The issue-13 case: on the glmark2 bunny a sphere of 3 % of the diagonal, distance filter, smooth falloff,
// alpha 1, pulling radius / 8 a sample with edges split past 1.5 mean edges; ten strokes of one pressed sample
// at the same surface point (brush axis along the inward normal) and one released sample. The replay wrote
// its per-vertex flags past their end once the strokes appended vertices ("double free or corruption" after
// the third stroke, exit 134; a heap-buffer-overflow under ASan).
TEST(ReplayCliDisplacement, RepeatedDisplacementWithSplittingKeepsTheHeap) {
  scanpaint::test::TempDir dir;
  Mesh bunny = io::read_mesh(scanpaint::test::glmark2_bunny_path());
  if (!bunny.has_normals()) compute_vertex_normals(bunny);
  const double mean_edge = test::mean_edge_length(bunny);
  const double radius = 0.03 * bounds(bunny).diagonal();
  char brush[512];
  std::snprintf(brush, sizeof brush,
                R"({"shape": "sphere", "radius": %.9g, "filter": "distance", "falloff": "smooth", "alpha": 1,)"
                R"( "displace": {"amount": %.9g, "direction": "pull", "max_edge_length": %.9g}})",
                radius, radius / 8, 1.5 * mean_edge);
  std::ofstream(dir / "BRUSH.json") << brush;
  const std::uint32_t v = 1000;
  const Vec3d tip = test::to_d(bunny.positions[v]);
  const Vec3d inward = -test::to_d(bunny.normals[v]).normalized();
  std::vector<Sample> samples;
  for (int stroke = 0; stroke < 10; ++stroke) {
    samples.push_back({tip, inward, true});
    samples.push_back({tip + 0.5 * radius * (-inward), inward, false});
  }
  write_poses(dir / "POSES.csv", samples, nullptr);
  const auto r = scanpaint::test::run({scanpaint::test::cli_path(), "replay", "--mesh",
                                       scanpaint::test::glmark2_bunny_path().string(), "--poses",
                                       (dir / "POSES.csv").string(), "--brush", (dir / "BRUSH.json").string(), "-o",
                                       (dir / "out.ply").string(), "--stats"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh out = io::read_mesh(dir / "out.ply");
  EXPECT_GT(out.vertex_count(), bunny.vertex_count() + 20) << "the strokes must split edges";
  const nlohmann::json stats = nlohmann::json::parse(r.out);
  EXPECT_EQ(stats["strokes"], 10);
  EXPECT_EQ(stats["pressed_samples"], 10);
  EXPECT_GT(stats["vertices_painted"].get<std::size_t>(), 100u);
  // Original vertices keep their indices: those far from the brush are where they were.
  std::size_t far = 0;
  for (std::size_t u = 0; u < bunny.vertex_count(); ++u) {
    if ((test::to_d(bunny.positions[u]) - tip).norm() < 3 * radius) continue;
    ++far;
    ASSERT_EQ(out.positions[u], bunny.positions[u]) << u;
  }
  EXPECT_GT(far, 30000u);
}

}  // namespace
}  // namespace scanpaint::paint
