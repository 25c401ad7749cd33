#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "io/mesh_io.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "volume/smoothing.h"

namespace scanpaint::volume {
namespace {

// A NRRD of a ball (float signed distance, radius 6 mm) in 0.75 mm voxels, origin (100, -50, 20) in LPS.
void write_ball_nrrd(const std::filesystem::path& path) {
  const int n = 20;
  std::string text = "NRRD0004\ntype: float\ndimension: 3\nsizes: 20 20 20\nendian: little\nencoding: raw\n"
                     "space: LPS\nspace directions: (0.75,0,0) (0,0.75,0) (0,0,0.75)\nspace origin: (100,-50,20)\n\n";
  std::ofstream out(path, std::ios::binary);
  out << text;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double d = std::sqrt(std::pow((x - 9.5) * 0.75, 2) + std::pow((y - 9.5) * 0.75, 2) + std::pow((z - 9.5) * 0.75, 2));
        const float v = static_cast<float>(6.0 - d);
        out.write(reinterpret_cast<const char*>(&v), 4);  // the test machine is little-endian, like the header says
      }
}

TEST(MeshFromVolumeCli, NrrdBallToPly) {
  test::TempDir dir;
  write_ball_nrrd(dir / "ball.nrrd");
  const auto r = test::run({test::cli_path(), "mesh-from-volume", (dir / "ball.nrrd").string(), "--iso", "0", "--smooth", "3",
                            "--stats", "-o", (dir / "ball.ply").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("closed: yes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("genus: 0"), std::string::npos) << r.out;
  const Mesh mesh = io::read_mesh(dir / "ball.ply");
  const SurfaceSummary s = summarize_surface(mesh);
  EXPECT_TRUE(s.closed);
  EXPECT_EQ(s.genus, 0);
  const double expected = 4.0 / 3 * std::numbers::pi * 216;
  EXPECT_NEAR(s.volume_mm3, expected, 0.02 * expected);
  // Centred at the origin plus 9.5 voxels.
  const Aabb box = bounds(mesh);
  const Vec3f centre = (box.min + box.max) / 2;
  EXPECT_NEAR(centre.x(), 100 + 9.5 * 0.75, 0.05);
  EXPECT_NEAR(centre.y(), -50 + 9.5 * 0.75, 0.05);
  EXPECT_NEAR(centre.z(), 20 + 9.5 * 0.75, 0.05);
}

TEST(MeshFromVolumeCli, BadInputExitsNonZeroAndWritesNothing) {
  test::TempDir dir;
  write_ball_nrrd(dir / "ball.nrrd");
  const auto none = test::run({test::cli_path(), "mesh-from-volume", (dir / "ball.nrrd").string(), "--iso", "100", "-o",
                               (dir / "out.ply").string()});
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("no surface at iso"), std::string::npos) << none.err;
  std::ofstream(dir / "bad.nii") << "not a nifti file";
  const auto bad = test::run({test::cli_path(), "mesh-from-volume", (dir / "bad.nii").string(), "--iso", "0", "-o",
                              (dir / "out.ply").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.nii"), std::string::npos) << bad.err;
  const auto format = test::run({test::cli_path(), "mesh-from-volume", (dir / "ball.nrrd").string(), "--iso", "0", "-o",
                                 (dir / "out.xyz").string()});
  EXPECT_EQ(format.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "out.ply"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.xyz"));
}

}  // namespace
}  // namespace scanpaint::volume
