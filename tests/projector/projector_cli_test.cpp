// `scanpaint emulate projector-touches` and `scanpaint calibrate-projector`, run as a user would.
#include <gtest/gtest.h>

#include <gmock/gmock.h>

#include <cmath>
#include <fstream>

#include "io/mesh_io.h"
#include "projector/calibration.h"
#include "projector/projector_file.h"
#include "projector/touches_csv.h"
#include "projector_scene.h"
#ifdef SCANPAINT_TEST_HAS_RENDER
#include "render/image.h"
#endif
#include "support/run.h"
#include "support/temp_dir.h"

namespace scanpaint::projector {
namespace {

using ::testing::HasSubstr;
using test::cli_path;
using test::run;

//! A ball of radius 15 cm on a 60 × 50 cm plate with a block, in metres.
std::filesystem::path write_object(const test::TempDir& dir) {
  Mesh m;
  test::append_mesh(m, test::grid_plane(12, 10, 0.05f), Vec3f::Ones(), Vec3f(-0.3f, -0.25f, 0));
  test::append_mesh(m, test::icosphere(2), Vec3f::Constant(0.15f), Vec3f(-0.05f, 0.02f, 0.15f));
  test::append_mesh(m, test::icosphere(1), Vec3f(0.08f, 0.06f, 0.1f), Vec3f(0.18f, -0.12f, 0.1f));
  m.units = LengthUnit::m;
  const auto path = dir / "object.ply";
  io::write_mesh(m, path);
  return path;
}

TEST(ProjectorCli, CalibratesTheVirtualProjectorsTouches) {
  const test::TempDir dir;
  const auto object = write_object(dir);
  const auto touches = dir / "touches.csv", truth = dir / "truth.json", out = dir / "projector.json";
  const auto emulated = run({cli_path(), "emulate", "projector-touches", "--object", object.string(), "--touches", "40",
                             "--backdrop", "--seed", "3", "-o", touches.string(), "--truth", truth.string()});
  ASSERT_EQ(emulated.exit_code, 0) << emulated.err;
  EXPECT_THAT(emulated.err, HasSubstr("40 touches"));
  const auto calibrated = run({cli_path(), "calibrate-projector", "--touches", touches.string(), "--width", "1920",
                               "--height", "1080", "-o", out.string()});
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.err;
  EXPECT_THAT(calibrated.out, HasSubstr(" px ("));
  EXPECT_THAT(calibrated.out, HasSubstr("touches inliers"));
  const ProjectorRecord hidden = read_projector(truth);
  const ProjectorRecord found = read_projector(out);
  EXPECT_EQ(found.model.width, 1920);
  EXPECT_EQ(found.touches, 40u);
  EXPECT_GE(found.inliers, 37u);
  EXPECT_EQ(found.tracker_units, LengthUnit::in);
  EXPECT_GT(found.rms_px, 0.1);
  EXPECT_LT(found.rms_px, 3.0);
  EXPECT_GT(found.rms_mm, 0.05);
  EXPECT_LT(found.rms_mm, 2.0);
  // Against the hidden projector, at the touched spots.
  std::vector<Eigen::Vector3d> points;
  for (const Touch& t : read_touches_csv(touches)) points.push_back(t.tracker);
  const double difference = reprojection_difference_px(hidden.model, found.model, points);
  std::cout << "calibrate-projector: rms " << found.rms_px << " px, " << found.rms_mm
            << " mm; against the hidden projector " << difference << " px\n";
  EXPECT_LT(difference, 1.0);
}

TEST(ProjectorCli, EmulateWithARegistrationPlacesTheObjectByIt) {
  const test::TempDir dir;
  const auto object = write_object(dir);
  std::ofstream(dir / "reg.json") << R"({"mesh_from_tracker": [[0.0254, 0, 0, 0], [0, 0.0254, 0, 0], [0, 0, 0.0254, -0.5], [0, 0, 0, 1]]})";
  const auto touches = dir / "touches.csv";
  const auto r = run({cli_path(), "emulate", "projector-touches", "--object", object.string(), "--registration",
                      (dir / "reg.json").string(), "--touches", "12", "--noise-in", "0", "-o", touches.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<Touch> t = read_touches_csv(touches);
  ASSERT_EQ(t.size(), 12u);
  // Tracker inches: the plate (z = 0 in the mesh) lies at z = 0.5 m = 19.685 in.
  double lowest = 1e9;
  for (const Touch& touch : t) lowest = std::min(lowest, touch.tracker.z());
  EXPECT_GT(lowest, 19.685 - 1e-3);
}

TEST(ProjectorCli, FailsClearlyAndWritesNothing) {
  const test::TempDir dir;
  const auto out = dir / "projector.json";
  // Touches on one plane.
  std::vector<Touch> flat;
  for (int i = 0; i < 30; ++i) flat.push_back({Eigen::Vector3d(i % 6, i / 6, 0.001 * (i % 2)), Eigen::Vector2d(100.0 * (i % 6), 100.0 * (i / 6))});
  write_touches_csv(flat, dir / "flat.csv");
  const auto planar = run({cli_path(), "calibrate-projector", "--touches", (dir / "flat.csv").string(), "--width", "1920",
                           "--height", "1080", "-o", out.string()});
  EXPECT_EQ(planar.exit_code, 1);
  EXPECT_THAT(planar.err, HasSubstr("flat.csv: the touches lie in a plane"));
  EXPECT_FALSE(std::filesystem::exists(out));
  std::ofstream(dir / "bad.csv") << "x,y,z,u,v\n1,2,3,4,5\n1,2,nan,4,5\n";
  const auto malformed = run({cli_path(), "calibrate-projector", "--touches", (dir / "bad.csv").string(), "--width",
                              "1920", "--height", "1080", "-o", out.string()});
  EXPECT_EQ(malformed.exit_code, 1);
  EXPECT_THAT(malformed.err, HasSubstr("bad.csv: line 3: column 3 (z)"));
  EXPECT_FALSE(std::filesystem::exists(out));
  const auto no_height = run({cli_path(), "calibrate-projector", "--touches", (dir / "bad.csv").string(), "--width",
                              "1920", "-o", out.string()});
  EXPECT_EQ(no_height.exit_code, 1);
  EXPECT_THAT(no_height.err, HasSubstr("--height"));
  const auto no_units = run({cli_path(), "emulate", "projector-touches", "--object", (dir / "missing.ply").string(),
                             "-o", (dir / "t.csv").string()});
  EXPECT_EQ(no_units.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "t.csv"));
}

}  // namespace
}  // namespace scanpaint::projector

namespace scanpaint::projector {
namespace {

TEST(ProjectorCli, ProjectorViewWritesTheProjectorsImage) {
  const test::TempDir dir;
  const auto object = write_object(dir);
  std::ofstream(dir / "reg.json") << R"({"mesh_from_tracker": [[0.0254, 0, 0, 0], [0, 0.0254, 0, 0], [0, 0, 0.0254, -0.5], [0, 0, 0, 1]]})";
  const auto truth = dir / "truth.json", touches = dir / "touches.csv", png = dir / "view.png";
  const auto emulated = run({cli_path(), "emulate", "projector-touches", "--object", object.string(), "--registration",
                             (dir / "reg.json").string(), "--width", "320", "--height", "180", "--fill", "0.5", "-o",
                             touches.string(), "--truth", truth.string()});
  ASSERT_EQ(emulated.exit_code, 0) << emulated.err;
  const auto view = run({cli_path(), "projector-view", object.string(), "--projector", truth.string(), "--registration",
                         (dir / "reg.json").string(), "-o", png.string()});
  ASSERT_EQ(view.exit_code, 0) << view.err;
  // A PNG of the projector's size: the object lit (white) in the middle, black around it (fill 0.5).
  std::ifstream in(png, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 24u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  const auto be32 = [&](std::size_t at) {
    return (std::uint32_t(std::uint8_t(bytes[at])) << 24) | (std::uint32_t(std::uint8_t(bytes[at + 1])) << 16) |
           (std::uint32_t(std::uint8_t(bytes[at + 2])) << 8) | std::uint32_t(std::uint8_t(bytes[at + 3]));
  };
  EXPECT_EQ(be32(16), 320u);
  EXPECT_EQ(be32(20), 180u);
#ifdef SCANPAINT_TEST_HAS_RENDER
  // The ball's centre, seen through the hidden projector, is lit; the image's corners (beyond the object) black.
  const render::RgbaImage image = render::read_image(png);
  const Eigen::Vector3d ball_centre_tracker = (Eigen::Vector3d(-0.05, 0.02, 0.15) - Eigen::Vector3d(0, 0, -0.5)) / 0.0254;
  const auto pixel = read_projector(truth).model.project(ball_centre_tracker);
  ASSERT_TRUE(pixel);
  const Rgba8 lit = image.at(static_cast<int>(std::lround(pixel->x())), static_cast<int>(std::lround(pixel->y())));
  EXPECT_GT(lit.r, 200);
  EXPECT_GT(lit.g, 200);
  for (const auto& [x, y] : {std::pair{0, 0}, std::pair{319, 0}, std::pair{0, 179}, std::pair{319, 179}})
    EXPECT_EQ(image.at(x, y), (Rgba8{0, 0, 0, 255})) << x << "," << y;
#endif
  // A missing projector file: exit 1, no image.
  const auto missing = run({cli_path(), "projector-view", object.string(), "--projector", (dir / "none.json").string(),
                            "-o", (dir / "none.png").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("none.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "none.png"));
}

}  // namespace
}  // namespace scanpaint::projector
