#include "paint/image_texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/errors.h"
#include "paint/canvas.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

using Quat = Eigen::Quaternionf;

constexpr int kW = 4, kH = 3;

// Every pixel different: (60x + 10, 80y + 20, 20(x + y), 255).
Rgba8 pixel(int x, int y) {
  return {static_cast<std::uint8_t>(60 * x + 10), static_cast<std::uint8_t>(80 * y + 20),
          static_cast<std::uint8_t>(20 * (x + y)), 255};
}

std::shared_ptr<io::ImageRgba8> test_image() {
  auto image = std::make_shared<io::ImageRgba8>();
  image->width = kW;
  image->height = kH;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) image->pixels.push_back(pixel(x, y));
  return image;
}

// A plane with pixels 0.5 mesh units square: 2 wide, 1.5 high.
TexturePlane tilted_plane() {
  TexturePlane p;
  p.origin = {0.5f, -0.2f, 1.0f};
  p.rotation = Quat(Eigen::AngleAxisf(0.7f, Vec3f(1, 2, 3).normalized()));
  p.width = 2.0f;
  p.height = 1.5f;
  return p;
}

ImageTexture texture(const TexturePlane& plane, TextureWrap wrap = TextureWrap::clamp) {
  ImageTextureOptions o;
  o.plane = plane;
  o.wrap = wrap;
  return ImageTexture(test_image(), o);
}

// Where on the plane (mesh coordinates) pixel (x, y)'s centre lies, computed in double from the documented
// layout: the image centred on the origin, right along rotation·x, up along rotation·y, top row first.
Vec3f pixel_centre(const TexturePlane& p, double x, double y, double along_normal = 0) {
  const Eigen::Matrix3d r = p.rotation.cast<double>().normalized().toRotationMatrix();
  const Eigen::Vector3d local(((x + 0.5) / kW - 0.5) * p.width, (0.5 - (y + 0.5) / kH) * p.height, along_normal);
  return (p.origin.cast<double>() + r * local).cast<float>();
}

TEST(ImageTexture, CornersLandOnTheirProjectionsFromEitherSide) {
  const TexturePlane plane = tilted_plane();
  const ImageTexture t = texture(plane);
  for (const auto& [x, y] : {std::pair{0, 0}, {kW - 1, 0}, {0, kH - 1}, {kW - 1, kH - 1}})
    for (const double depth : {-2.0, 0.0, 0.3, 5.0})
      EXPECT_EQ(t.color_at(0, pixel_centre(plane, x, y, depth)), pixel(x, y)) << x << " " << y << " " << depth;
  // The image's own corners are within the corner pixels.
  EXPECT_EQ(t.color_at(0, pixel_centre(plane, -0.49, -0.49)), pixel(0, 0));
  EXPECT_EQ(t.color_at(0, pixel_centre(plane, kW - 0.51, kH - 0.51)), pixel(kW - 1, kH - 1));
  const Eigen::Vector2f uv = t.project(pixel_centre(plane, -0.5, -0.5, 1.0));
  EXPECT_NEAR(uv.x(), 0.0f, 1e-5f);
  EXPECT_NEAR(uv.y(), 0.0f, 1e-5f);
  EXPECT_FLOAT_EQ(t.detail_length(), 0.5f);
}

TEST(ImageTexture, EveryPixelCentreShowsItsPixelAndBilinearBetween) {
  const TexturePlane plane = tilted_plane();
  const ImageTexture t = texture(plane);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) ASSERT_EQ(t.color_at(0, pixel_centre(plane, x, y)), pixel(x, y));
  // Halfway between (0, 0) and (1, 0): the mean (10, 20, 0) and (70, 20, 20).
  EXPECT_EQ(t.color_at(0, pixel_centre(plane, 0.5, 0)), (Rgba8{40, 20, 10, 255}));
  // In the middle of four pixels: the mean of (70, 100, 40), (130, 100, 60), (70, 180, 60), (130, 180, 80).
  EXPECT_EQ(t.color_at(0, pixel_centre(plane, 1.5, 1.5)), (Rgba8{100, 140, 60, 255}));
}

TEST(ImageTexture, MovingTurningAndScalingThePlaneMovesThePattern) {
  const TexturePlane plane = tilted_plane();
  const ImageTexture t = texture(plane);
  const Eigen::Matrix3f r = plane.rotation.toRotationMatrix();

  // Moved one pixel (0.5) to the image's right: pixel (0, 0) is now where pixel (1, 0) was.
  TexturePlane moved = plane;
  moved.origin += 0.5f * r.col(0);
  const ImageTexture tm = texture(moved);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x + 1 < kW; ++x) ASSERT_EQ(tm.color_at(0, pixel_centre(plane, x + 1, y)), pixel(x, y));
  EXPECT_EQ(tm.color_at(0, pixel_centre(plane, 0, 0)).a, 0);  // now left of the image

  // Turned a quarter turn about its normal: the image's right now points along the old up, so the
  // top-left pixel (plane coordinates (-0.75, 0.5)) sits at (-0.5, -0.75) of the old frame.
  TexturePlane turned = plane;
  turned.rotation = plane.rotation * Quat(Eigen::AngleAxisf(static_cast<float>(M_PI / 2), Vec3f::UnitZ()));
  const ImageTexture tt = texture(turned);
  EXPECT_EQ(tt.color_at(0, plane.origin + r * Vec3f(-0.5f, -0.75f, 0)), pixel(0, 0));
  EXPECT_EQ(tt.color_at(0, plane.origin + r * Vec3f(0.5f, 0.75f, 0)), pixel(kW - 1, kH - 1));

  // Twice as large: every pixel centre twice as far from the origin.
  TexturePlane scaled = plane;
  scaled.width *= 2;
  scaled.height *= 2;
  const ImageTexture ts = texture(scaled);
  EXPECT_FLOAT_EQ(ts.detail_length(), 1.0f);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const Vec3f p = pixel_centre(plane, x, y);
      ASSERT_EQ(ts.color_at(0, plane.origin + 2.0f * (p - plane.origin)), pixel(x, y));
    }

  // Any move, turn or scale applied to the plane and the positions together leaves the paint alone.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.2f, 1.2f);
  const Quat q(Eigen::AngleAxisf(1.1f, Vec3f(-2, 1, 0.5f).normalized()));
  const Vec3f shift(0.3f, -1.0f, 2.0f);
  TexturePlane all = plane;
  all.origin = q * plane.origin + shift;
  all.rotation = q * plane.rotation;
  all.width *= 1.5f;
  all.height *= 1.5f;
  const ImageTexture ta = texture(all, TextureWrap::tile);
  const ImageTexture tile = texture(plane, TextureWrap::tile);
  for (int i = 0; i < 500; ++i) {
    const Vec3f p(u(rng), u(rng), u(rng));
    const Vec3f p2 = q * (plane.origin + 1.5f * (p - plane.origin)) + shift;
    const Rgba8 a = tile.color_at(0, p), b = ta.color_at(0, p2);
    // Bilinear weights may differ in the last bits: a byte at most, unless the point sits on a tile seam.
    ASSERT_NEAR(a.r, b.r, 1);
    ASSERT_NEAR(a.g, b.g, 1);
    ASSERT_NEAR(a.b, b.b, 1);
  }
}

TEST(ImageTexture, ClampPaintsNothingOutsideTileRepeats) {
  TexturePlane plane;  // xy-plane, 2 x 1.5, centred on the origin
  plane.width = 2.0f;
  plane.height = 1.5f;
  const ImageTexture clamp = texture(plane), tile = texture(plane, TextureWrap::tile);
  const Vec3f right(2.0f, 0, 0), up(0, 1.5f, 0);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const Vec3f p = pixel_centre(plane, x, y);
      for (const Vec3f& shift : {Vec3f(right), Vec3f(-up), Vec3f(3 * right + 2 * up)}) {
        ASSERT_EQ(clamp.color_at(0, p + shift), (Rgba8{0, 0, 0, 0}));
        ASSERT_EQ(tile.color_at(0, p + shift), pixel(x, y));
      }
    }
  // Just inside the right edge, on row 1: clamp shows the edge pixel; tile mixes it with column 0 of the
  // next tile (u·W - 0.5 = 3.48).
  const Vec3f edge(0.99f, 0.0f, 0.0f);
  EXPECT_EQ(clamp.color_at(0, edge), pixel(3, 1));
  const Rgba8 mixed = tile.color_at(0, edge);
  EXPECT_NEAR(mixed.r, 0.52 * 190 + 0.48 * 10, 1);
  EXPECT_NEAR(mixed.b, 0.52 * 80 + 0.48 * 20, 1);
}

TEST(ImageTexture, RefusesUnusablePlanesAndImages) {
  EXPECT_THROW(ImageTexture(nullptr, {}), InvalidInput);
  auto empty = std::make_shared<io::ImageRgba8>();
  EXPECT_THROW(ImageTexture(empty, {}), InvalidInput);
  ImageTextureOptions o;
  o.plane.rotation = Quat(0, 0, 0, 0);
  EXPECT_THROW(ImageTexture(test_image(), o), InvalidInput);
  o = {};
  o.plane.width = 0;
  EXPECT_THROW(ImageTexture(test_image(), o), InvalidInput);
  o = {};
  o.plane.height = NAN;
  EXPECT_THROW(ImageTexture(test_image(), o), InvalidInput);
  o = {};
  o.plane.origin.x() = INFINITY;
  EXPECT_THROW(ImageTexture(test_image(), o), InvalidInput);
  // A rotation that is not unit is normalized.
  o = {};
  o.plane.rotation = Quat(2, 0, 0, 0);
  EXPECT_EQ(ImageTexture(test_image(), o).color_at(0, {-0.375f, 1.0f / 3.0f, 0}), pixel(0, 0));
}

TEST(ImageTexture, CanvasPaintsEachVertexItsPixel) {
  // A grid whose vertices sit on the pixel centres of the tilted plane.
  const TexturePlane plane = tilted_plane();
  Mesh m = scanpaint::test::grid_plane(kW - 1, kH - 1, 0.5f, Vec3f(-0.75f, -0.5f, 0.0f));
  const Eigen::Matrix3f r = plane.rotation.toRotationMatrix();
  for (Vec3f& p : m.positions) p = plane.origin + r * p;
  compute_vertex_normals(m);
  m.colors.assign(m.vertex_count(), Rgba8{255, 255, 255, 255});
  Brush brush;
  brush.shape.radius = 3.0f;
  brush.occlusion = Occlusion::none;
  ImageTextureOptions o;
  o.plane = plane;
  brush.source = std::make_shared<ImageTexture>(test_image(), o);
  Canvas canvas(m, brush);
  canvas.paint(BrushPose::pointing(plane.origin + r.col(2), -r.col(2)));
  canvas.end_stroke();
  for (int iy = 0; iy < kH; ++iy)
    for (int ix = 0; ix < kW; ++ix)
      EXPECT_EQ(m.colors[static_cast<std::size_t>(iy * kW + ix)], pixel(ix, kH - 1 - iy)) << ix << " " << iy;
}

TEST(ImageTexture, TheImageAlphaScalesThePaint) {
  // One opaque, one half-transparent and one transparent pixel over the bottom row of a 3 x 2 grid (the top
  // row lies outside the image).
  auto image = std::make_shared<io::ImageRgba8>();
  image->width = 3;
  image->height = 1;
  image->pixels = {{0, 0, 255, 255}, {0, 0, 255, 128}, {0, 0, 255, 0}};
  ImageTextureOptions o;
  o.plane.width = 3;
  o.plane.height = 1;
  Mesh m = scanpaint::test::grid_plane(2, 1, 1.0f, Vec3f(-1, 0, 0));
  compute_vertex_normals(m);
  m.colors.assign(m.vertex_count(), Rgba8{255, 255, 255, 255});
  Brush brush;
  brush.shape.radius = 3.0f;
  brush.source = std::make_shared<ImageTexture>(image, o);
  paint_sample(m, brush, BrushPose::pointing({0, 0, 1}, -Vec3f::UnitZ()));
  EXPECT_EQ(m.colors[0], (Rgba8{0, 0, 255, 255}));
  EXPECT_EQ(m.colors[1], (Rgba8{127, 127, 255, 255}));  // 255 · (1 - 128/255), rounded
  for (std::size_t v = 2; v < 6; ++v) EXPECT_EQ(m.colors[v], (Rgba8{255, 255, 255, 255})) << v;  // untouched
}

}  // namespace
}  // namespace scanpaint::paint
