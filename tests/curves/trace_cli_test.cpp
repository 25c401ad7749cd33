// `scanpaint trace` end to end: a recorded session (POSES.csv through a registration) tracing the four sides
// of a square on a curved grid, then a fifth stroke added to the saved network; bad input writes nothing.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/mesh_io.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

using ::testing::HasSubstr;

double cli_height(double x, double y) { return 0.2 * x * x - 0.1 * x * y + 0.1 * y * y * y; }

Mesh cli_mesh() {
  Mesh mesh = test::grid_plane(30, 30, 0.1f);
  for (Vec3f& p : mesh.positions) p.z() = static_cast<float>(cli_height(p.x() - 1.0, p.y() - 1.0));
  return mesh;
}

// mesh_from_tracker: scale 2, a rotation, a translation; the log is in the tracker frame.
struct CliPlacement {
  double scale = 2.0;
  Eigen::Quaterniond rotation{Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, -2, 0.5).normalized())};
  Eigen::Vector3d translation{0.3, -0.7, 1.1};
  Eigen::Vector3d to_tracker(const Eigen::Vector3d& mesh_point) const {
    return rotation.conjugate() * (mesh_point - translation) / scale;
  }
};

// Strokes along segments of the surface (x, y; z on the surface), 0.03 apart, each followed by a lifted sample
// (or, without release_between, one stroke through all the segments).
void write_strokes(const std::filesystem::path& path, const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& strokes,
                   const CliPlacement& placement, bool release_between = true) {
  std::ofstream out(path);
  out << "t,x,y,z,qw,qx,qy,qz,pressed\n";
  double t = 0;
  const auto sample = [&](const Eigen::Vector3d& mesh_point, bool pressed) {
    const Eigen::Vector3d p = placement.to_tracker(mesh_point);
    char line[256];
    std::snprintf(line, sizeof line, "%.4f,%.17g,%.17g,%.17g,1,0,0,0,%d\n", t, p.x(), p.y(), p.z(), pressed ? 1 : 0);
    out << line;
    t += 0.01;
  };
  for (const auto& [a, b] : strokes) {
    const int n = static_cast<int>(std::ceil((b - a).norm() / 0.03)) + 1;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d q = a + (b - a) * (static_cast<double>(k) / (n - 1));
      sample({q.x(), q.y(), cli_height(q.x() - 1, q.y() - 1) + 0.004}, true);
    }
    if (release_between) sample({b.x(), b.y(), 1.0}, false);
  }
  if (!release_between) sample({0.0, 0.0, 1.0}, false);
}

void write_registration(const std::filesystem::path& path, const CliPlacement& p) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = p.scale * p.rotation.toRotationMatrix();
  m.topRightCorner<3, 1>() = p.translation;
  nlohmann::json j;
  j["mesh_from_tracker"] = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) j["mesh_from_tracker"].push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  std::ofstream(path) << j.dump(2);
}

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The `patch` face property of a binary PLY written by scanpaint (float x y z vertices, no other property).
std::vector<std::uint32_t> read_patch_labels(const std::filesystem::path& path, std::size_t vertices, std::size_t faces) {
  const std::string bytes = slurp(path);
  const std::size_t body = bytes.find("end_header\n");
  EXPECT_NE(body, std::string::npos);
  EXPECT_THAT(bytes.substr(0, body), HasSubstr("property list uchar int vertex_indices\nproperty uint patch\n"));
  std::vector<std::uint32_t> labels(faces);
  const std::size_t first = body + 11 + 12 * vertices;
  EXPECT_EQ(bytes.size(), first + 17 * faces);
  for (std::size_t f = 0; f < faces && first + 17 * f + 17 <= bytes.size(); ++f)
    std::memcpy(&labels[f], bytes.data() + first + 17 * f + 13, 4);
  return labels;
}

TEST(TraceCli, FourStrokesMakeAQuadrilateralPatchAndItsSurface) {
  test::TempDir dir;
  const Mesh mesh = cli_mesh();
  io::write_mesh(mesh, dir / "grid.ply");
  const CliPlacement placement;
  write_registration(dir / "reg.json", placement);
  write_strokes(dir / "poses.csv",
                {{{1.0, 1.0}, {2.0, 1.0}}, {{2.0, 1.06}, {2.0, 2.0}}, {{2.04, 2.0}, {1.0, 2.0}}, {{1.0, 2.0}, {1.0, 0.9}}},
                placement);
  const test::RunResult r = test::run({test::cli_path(), "trace", (dir / "grid.ply").string(), "--poses",
                                       (dir / "poses.csv").string(), "--registration", (dir / "reg.json").string(),
                                       "-o", (dir / "curves.json").string(), "--patches", (dir / "patches.ply").string(),
                                       "--surfaces", (dir / "surfaces.obj").string(), "--snap", "0.15",
                                       "--max-distance", "0.05"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("traced 4 strokes into 4 curves"));
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "curves.json"));
  EXPECT_EQ(j["curves"].size(), 4u);
  EXPECT_EQ(j["nodes"].size(), 4u);
  EXPECT_EQ(j["arcs"].size(), 4u);
  ASSERT_EQ(j["patches"].size(), 2u);
  int quads = 0;
  for (const auto& p : j["patches"])
    if (p["quadrilateral"].get<bool>()) {
      ++quads;
      EXPECT_EQ(p["faces"], 200);
      EXPECT_LT(p["fit"]["max_deviation"].get<double>(), 1e-3);
    }
  EXPECT_EQ(quads, 1);

  const Mesh patches = io::read_mesh(dir / "patches.ply");
  EXPECT_EQ(patches.positions, mesh.positions);
  EXPECT_EQ(patches.triangles, mesh.triangles);
  const std::vector<std::uint32_t> labels = read_patch_labels(dir / "patches.ply", mesh.vertex_count(), mesh.face_count());
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const Triangle& t = mesh.triangles[f];
    const Vec3f c = (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0f;
    const bool inside = c.x() > 1 && c.x() < 2 && c.y() > 1 && c.y() < 2;
    EXPECT_EQ(labels[f] != labels[0], inside) << f;
  }
  const std::string obj = slurp(dir / "surfaces.obj");
  EXPECT_THAT(obj, HasSubstr("cstype bspline\ndeg 3 3\nsurf 0 1 0 1 "));
  std::size_t curves = 0;
  for (std::size_t at = obj.find("\ncurv "); at != std::string::npos; at = obj.find("\ncurv ", at + 1)) ++curves;
  EXPECT_EQ(curves, 4u);

  // A diagonal added to the saved network cuts the square into two triangles: no quadrilateral any more.
  write_strokes(dir / "diagonal.csv", {{{1.02, 1.02}, {1.98, 1.98}}}, placement);
  const test::RunResult again = test::run({test::cli_path(), "trace", (dir / "grid.ply").string(), "--poses",
                                           (dir / "diagonal.csv").string(), "--registration", (dir / "reg.json").string(),
                                           "--network", (dir / "curves.json").string(), "-o",
                                           (dir / "curves2.json").string(), "--snap", "0.15"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const nlohmann::json k = nlohmann::json::parse(slurp(dir / "curves2.json"));
  EXPECT_EQ(k["curves"].size(), 5u);
  EXPECT_EQ(k["arcs"].size(), 5u);  // the diagonal joins two corners: the sides stay whole
  EXPECT_EQ(k["patches"].size(), 3u);
  for (const auto& p : k["patches"]) EXPECT_FALSE(p["quadrilateral"].get<bool>());
}

TEST(TraceCli, AnOutlineInOneStrokeIsCutAtItsCorners) {
  test::TempDir dir;
  io::write_mesh(cli_mesh(), dir / "grid.ply");
  const CliPlacement placement;
  // One stroke round the square (a pressed run with no release between the sides), starting mid-side.
  write_strokes(dir / "outline.csv",
                {{{1.5, 1.0}, {2.0, 1.0}}, {{2.0, 1.0}, {2.0, 2.0}}, {{2.0, 2.0}, {1.0, 2.0}}, {{1.0, 2.0}, {1.0, 1.0}},
                 {{1.0, 1.0}, {1.44, 1.0}}},
                placement, /*release_between=*/false);
  const auto run_with = [&](const std::string& corners) {
    return test::run({test::cli_path(), "trace", (dir / "grid.ply").string(), "--poses", (dir / "outline.csv").string(),
                      "--registration", (dir / "reg.json").string(), "-o", (dir / "curves.json").string(), "--snap",
                      "0.15", "--corners", corners});
  };
  write_registration(dir / "reg.json", placement);
  for (const std::string corners : {"0", "60"}) {
    const test::RunResult r = run_with(corners);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(slurp(dir / "curves.json"));
    bool quad = false;
    for (const auto& p : j["patches"]) quad = quad || p["quadrilateral"].get<bool>();
    EXPECT_EQ(j["curves"].size(), corners == "0" ? 1u : 4u);
    EXPECT_EQ(quad, corners != "0");
  }
  EXPECT_EQ(run_with("nan").exit_code, 1);
}

TEST(TraceCli, BadInputWritesNothing) {
  test::TempDir dir;
  io::write_mesh(cli_mesh(), dir / "grid.ply");
  const CliPlacement placement;
  write_strokes(dir / "poses.csv", {{{1.0, 1.0}, {2.0, 1.0}}}, placement);
  std::ofstream(dir / "bad.json") << "{\"format\": \"scanpaint-curves\",\n \"version\": }";
  test::RunResult r = test::run({test::cli_path(), "trace", (dir / "grid.ply").string(), "--poses",
                                 (dir / "poses.csv").string(), "--network", (dir / "bad.json").string(), "-o",
                                 (dir / "out.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("bad.json: line 2"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.json"));
  r = test::run({test::cli_path(), "trace", (dir / "grid.ply").string(), "--poses", (dir / "missing.csv").string(),
                 "-o", (dir / "out.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("missing.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.json"));
  r = test::run({test::cli_path(), "trace", (dir / "grid.ply").string(), "--poses", (dir / "poses.csv").string(),
                 "-o", (dir / "out.json").string(), "--patches", (dir / "patches.obj").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("--patches writes PLY"));
  r = test::run({test::cli_path(), "trace", (dir / "grid.ply").string(), "--poses", (dir / "poses.csv").string(),
                 "-o", (dir / "out.json").string(), "--snap", "nan"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "out.json"));
}

}  // namespace
}  // namespace scanpaint
