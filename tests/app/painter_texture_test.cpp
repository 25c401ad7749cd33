// The painter shows a textured mesh's texture: a document holding a textured square, drawn by the painter
// through the OpenGL renderer on a headless EGL context (Mesa llvmpipe), has the texture's colours where
// its UVs put them; vertex paint from a mouse stroke tints the texture there (colour = texel x vertex colour).
#include <gtest/gtest.h>

#include <memory>

#include "app/painter.h"
#include "render/gl_error.h"
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

// The square [-1, 1]^2 in z = 0 (a 16 x 16 grid), UVs (x + 1) / 2, (y + 1) / 2, and a texture of four solid
// quadrants: red top left, green top right, blue bottom left, white bottom right (rows top first).
constexpr Rgba8 kQuadrants[4] = {{230, 30, 30, 255}, {30, 220, 30, 255}, {30, 30, 230, 255}, {255, 255, 255, 255}};

Mesh textured_square() {
  Mesh m = test::grid_plane(16, 16, 0.125f, Vec3f(-1, -1, 0));
  for (const Vec3f& p : m.positions) m.uvs.emplace_back((p.x() + 1) / 2, (p.y() + 1) / 2);
  m.uv_triangles = m.triangles;
  Texture t;
  t.name = "quadrants.png";
  t.width = t.height = 32;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) t.texels.push_back(kQuadrants[(y >= 16 ? 2 : 0) + (x >= 16 ? 1 : 0)]);
  m.textures.push_back(t);
  return m;
}

// The channel that is high in a quadrant colour is high in the pixel, the low ones low (lit by the
// headlight, with a little specular).
bool shows(Rgba8 pixel, Rgba8 color) {
  const auto ok = [](int got, int want) { return want > 200 ? got > 160 : got < 80; };
  return ok(pixel.r, color.r) && ok(pixel.g, color.g) && ok(pixel.b, color.b);
}

class PainterTextureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      context_ = std::make_unique<render::HeadlessContext>();
    } catch (const render::GlError& e) {
      GTEST_SKIP() << "no headless OpenGL context: " << e.what();
    }
    renderer_ = std::make_unique<render::GlRenderer>(render::GlRendererOptions{.offscreen = true});
    painter_ = std::make_unique<Painter>(*renderer_);
    painter_->document().session_options.journal.sync = false;
    painter_->view().set_viewport(kSize, kSize);
    ASSERT_TRUE(painter_->document().set_mesh(textured_square(), dir_ / "square.obj"));
    painter_->view().camera.elevation_deg = 0;
    painter_->view().camera.azimuth_deg = 0;
  }
  void TearDown() override {
    painter_.reset();
    renderer_.reset();
    context_.reset();
  }
  Rgba8 pixel_at(const Vec3f& p) {
    const auto px = painter_->view().camera.project(p, kSize, kSize);
    EXPECT_TRUE(px);
    return px ? image_.at(static_cast<int>(px->x()), static_cast<int>(px->y())) : Rgba8{};
  }
  static constexpr int kSize = 200;
  test::TempDir dir_;
  std::unique_ptr<render::HeadlessContext> context_;
  std::unique_ptr<render::GlRenderer> renderer_;
  std::unique_ptr<Painter> painter_;
  render::RgbaImage image_;
};

TEST_F(PainterTextureTest, ShowsTheTextureAndVertexPaintTintsIt) {
  painter_->draw_frame();
  image_ = renderer_->read_pixels();
  EXPECT_GT(renderer_->counters().texture_bytes, 0u);
  const Vec3f centres[4] = {{-0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}};
  for (int q = 0; q < 4; ++q) {
    const Rgba8 c = pixel_at(centres[q]);
    EXPECT_TRUE(shows(c, kQuadrants[q])) << "quadrant " << q << ": " << int(c.r) << " " << int(c.g) << " " << int(c.b);
  }
  // Paint the white quadrant's vertices blue-ish through the document's canvas (as a stroke does): the
  // texture's white there turns to the paint; the other quadrants keep their texels.
  ASSERT_TRUE(painter_->document().mesh().has_colors());
  paint::Brush brush = painter_->brushes().brush();
  brush.shape.radius = 0.3f;
  brush.source = std::make_shared<paint::SolidColor>(Rgba8{20, 40, 230, 255});
  ASSERT_TRUE(painter_->brushes().set_brush(brush));
  const auto px = painter_->view().camera.project(centres[3], kSize, kSize);
  ASSERT_TRUE(px);
  painter_->tools().mouse_move(px->x(), px->y());
  painter_->tools().mouse_button(MouseButton::left, true, px->x(), px->y(), 0);
  for (int i = 1; i <= 4; ++i) painter_->tools().mouse_move(px->x() + static_cast<float>(i), px->y());
  painter_->tools().mouse_button(MouseButton::left, false, px->x() + 4, px->y(), 0);
  painter_->draw_frame();
  image_ = renderer_->read_pixels();
  EXPECT_TRUE(shows(pixel_at(centres[3]), kQuadrants[2]));  // white texel x blue paint: blue
  EXPECT_TRUE(shows(pixel_at(centres[0]), kQuadrants[0]));
  EXPECT_TRUE(shows(pixel_at(centres[1]), kQuadrants[1]));
}

}  // namespace
}  // namespace scanpaint::app
