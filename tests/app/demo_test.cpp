// The demo's headless session: the virtual Fastrak scans the bunny, the registration is automatic, each
// brush paints a stroke, and the outputs appear.
#include "app/demo.h"

#include <gtest/gtest.h>

#include <sstream>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "render/image.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

TEST(Demo, HeadlessSessionRegistersPaintsAndWrites) {
  test::TempDir dir;
  DemoOptions options;
  options.mesh = test::glmark2_bunny_path();
  options.output_dir = dir / "out";
  options.quick = true;
  options.width = 320;
  options.height = 240;
  std::ostringstream log;
  const DemoReport report = run_headless_demo(options, log);
  SCOPED_TRACE(log.str());

  ASSERT_TRUE(report.registration);
  EXPECT_GT(report.registration_samples, 200u);
  EXPECT_LT(report.registration_error_relative, 0.02) << "against the virtual Fastrak's hidden placement";
  // One stroke per planned brush and one with the mouse.
  EXPECT_GE(report.strokes.size(), 5u);
  EXPECT_EQ(report.strokes.back(), "mouse sphere");
  EXPECT_GT(report.vertices_painted, 500u);
  EXPECT_GT(report.samples_painted, 50u);
  // The lazy redraw sent a small share of the mesh per sample.
  const Mesh painted = read_mesh(dir / "out" / "bunny-painted.ply");
  const std::uint64_t full = painted.vertex_count() * 30 + painted.face_count() * 12;
  EXPECT_LT(report.partial_upload_bytes / std::max<std::size_t>(report.samples_painted, 1), full / 50);

  // The files it lists exist; the PLY and GLB hold the same paint, on the original vertices.
  const Mesh original = read_mesh(test::glmark2_bunny_path());
  ASSERT_EQ(painted.vertex_count(), original.vertex_count());
  const Mesh glb = read_mesh(dir / "out" / "bunny-painted.glb");
  EXPECT_EQ(glb.colors, painted.colors);
  std::size_t coloured = 0;
  for (const Rgba8& c : painted.colors) coloured += !(c == Rgba8{255, 255, 255, 255});
  EXPECT_GT(coloured, 500u);
  for (const auto& f : report.files) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  const auto front = dir / "out" / "bunny-painted-az000.png";
  if (std::filesystem::exists(front)) {
    const render::RgbaImage image = render::read_image(front);
    EXPECT_EQ(image.width, 320);
    // Paint shows in the render: some strongly coloured pixels.
    int saturated = 0;
    for (const Rgba8& p : image.pixels) saturated += std::max({p.r, p.g, p.b}) - std::min({p.r, p.g, p.b}) > 80;
    EXPECT_GT(saturated, 100);
  }
  EXPECT_NE(log.str().find("wrote"), std::string::npos);
}

TEST(Demo, MissingMeshIsAnError) {
  test::TempDir dir;
  DemoOptions options;
  options.mesh = dir / "missing.obj";
  options.output_dir = dir / "out";
  std::ostringstream log;
  EXPECT_THROW(run_headless_demo(options, log), IoError);
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
}  // namespace scanpaint::app
