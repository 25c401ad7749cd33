// Channels (color_source.h): what a brush paints into, checked through a Canvas and the file formats.
#include "paint/color_source.h"

#include <gtest/gtest.h>

#include <random>

#include "io/mesh_io.h"
#include "paint/canvas.h"
#include "paint/solid_texture.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

const Vec3f kTip(1.5f, 1.5f, 0.2f);
constexpr float kRadius = 0.8f;

// A grid in z = 0 with random colours and coefficients.
Mesh coloured_grid() {
  Mesh m = scanpaint::test::grid_plane(60, 60, 0.05f);
  compute_vertex_normals(m);
  scanpaint::test::randomize_colors(m, 1);
  std::mt19937 rng(2);
  m.materials.resize(m.vertex_count());
  for (Material& mat : m.materials)
    mat = {static_cast<std::uint8_t>(rng() & 255), static_cast<std::uint8_t>(rng() & 255)};
  return m;
}

enum class Where { inside, outside, edge };

Where where(const Mesh& m, std::size_t v) {
  const double d = (m.positions[v] - kTip).cast<double>().norm();
  return d < kRadius - 1e-4 ? Where::inside : d > kRadius + 1e-4 ? Where::outside : Where::edge;
}

Mesh paint_once(Mesh m, Channels channels, std::shared_ptr<const ColorSource> source) {
  Brush brush;
  brush.shape.radius = kRadius;
  brush.channels = channels;
  brush.source = std::move(source);
  Canvas canvas(m, brush);
  canvas.paint(BrushPose::pointing(kTip, -Vec3f::UnitZ()));
  canvas.end_stroke();
  return m;
}

// Rec. 601 luminance, computed here independently of paint/filter.
std::uint8_t expected_luminance(Rgba8 c) {
  return static_cast<std::uint8_t>(std::lround(0.299 * c.r + 0.587 * c.g + 0.114 * c.b));
}

TEST(Channels, PaintingShininessChangesOnlyShininess) {
  const Mesh before = coloured_grid();
  const Mesh after = paint_once(before, {false, false, true}, std::make_shared<SolidColor>(Rgba8{80, 80, 80, 255}));
  EXPECT_EQ(after.colors, before.colors);  // bit for bit
  int inside = 0;
  for (std::size_t v = 0; v < before.vertex_count(); ++v) {
    ASSERT_EQ(after.materials[v].specular, before.materials[v].specular) << v;
    const Where w = where(before, v);
    if (w == Where::inside) {
      ++inside;
      ASSERT_EQ(after.materials[v].shininess, 80) << v;
    } else if (w == Where::outside) {
      ASSERT_EQ(after.materials[v].shininess, before.materials[v].shininess) << v;
    }
  }
  EXPECT_GT(inside, 500);
  EXPECT_EQ(after.positions, before.positions);
  EXPECT_EQ(after.normals, before.normals);
}

TEST(Channels, ATextureOnTheCoefficientsGivesItsLuminance) {
  SolidTextureOptions o;
  o.pattern = SolidPattern::marble;
  o.scale = 0.3f;
  o.colors = {Rgba8{10, 200, 40, 255}, Rgba8{250, 30, 120, 255}};
  const auto marble = std::make_shared<SolidTexture>(o);
  const Mesh before = coloured_grid();
  const Mesh specular = paint_once(before, {false, true, false}, marble);
  const Mesh all = paint_once(before, {true, true, true}, marble);
  EXPECT_EQ(specular.colors, before.colors);
  for (std::size_t v = 0; v < before.vertex_count(); ++v) {
    ASSERT_EQ(specular.materials[v].shininess, before.materials[v].shininess);
    if (where(before, v) != Where::inside) continue;
    const Rgba8 paint = marble->color_at(0, before.positions[v]);
    ASSERT_EQ(specular.materials[v].specular, expected_luminance(paint)) << v;
    ASSERT_EQ(all.colors[v], paint) << v;
    ASSERT_EQ(all.materials[v], (Material{expected_luminance(paint), expected_luminance(paint)})) << v;
  }
}

TEST(Channels, PaintedCoefficientsSurvivePlyAndGlb) {
  SolidTextureOptions o;
  o.scale = 0.1f;
  o.colors = {Rgba8{0, 0, 0, 255}, Rgba8{255, 255, 255, 255}};
  const Mesh painted =
      paint_once(paint_once(coloured_grid(), {false, false, true}, std::make_shared<SolidColor>(Rgba8{9, 9, 9, 255})),
                 {false, true, false}, std::make_shared<SolidTexture>(o));
  scanpaint::test::TempDir dir;
  for (const char* file : {"painted.ply", "painted.glb"}) {
    io::write_mesh(painted, dir / file);
    const Mesh back = io::read_mesh(dir / file);
    ASSERT_TRUE(back.has_materials()) << file;
    EXPECT_EQ(back.materials, painted.materials) << file;
    EXPECT_EQ(back.colors, painted.colors) << file;
  }
  io::WriteOptions ascii;
  ascii.ascii = true;
  io::write_mesh(painted, dir / "ascii.ply", ascii);
  EXPECT_EQ(io::read_mesh(dir / "ascii.ply").materials, painted.materials);
}

TEST(Channels, UndoRestoresTheCoefficients) {
  Mesh m = coloured_grid();
  const Mesh before = m;
  Brush brush;
  brush.shape.radius = kRadius;
  brush.channels = {false, true, true};
  brush.source = std::make_shared<SolidColor>(Rgba8{200, 200, 200, 255});
  Canvas canvas(m, brush);
  canvas.paint(BrushPose::pointing(kTip, -Vec3f::UnitZ()));
  canvas.end_stroke();
  ASSERT_NE(m.materials, before.materials);
  canvas.undo();
  EXPECT_EQ(m.materials, before.materials);
  EXPECT_EQ(m.colors, before.colors);
}

}  // namespace
}  // namespace scanpaint::paint
