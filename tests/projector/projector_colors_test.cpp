// What the projector casts: paint only, the whole model, and compensation for the object's own colour,
// checked by simulating the lit surface (albedo × light per channel in linear light) on a synthetic albedo.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/errors.h"
#include "projector/projector_colors.h"

namespace scanpaint::projector {
namespace {

TEST(ProjectorColors, TheSrgbCurveMatchesItsDefinitionAndRoundTripsEveryByte) {
  // IEC 61966-2-1 by hand at three points: the linear toe, the joint, the middle.
  EXPECT_NEAR(srgb_to_linear(10), 10 / 255.0 / 12.92, 1e-7);
  EXPECT_NEAR(srgb_to_linear(128), std::pow((128 / 255.0 + 0.055) / 1.055, 2.4), 1e-7);
  EXPECT_NEAR(srgb_to_linear(128), 0.2158605, 1e-6);
  EXPECT_EQ(srgb_to_linear(0), 0.0f);
  EXPECT_EQ(srgb_to_linear(255), 1.0f);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(linear_to_srgb(srgb_to_linear(static_cast<std::uint8_t>(i))), i);
  EXPECT_EQ(linear_to_srgb(-1.0f), 0);
  EXPECT_EQ(linear_to_srgb(2.0f), 255);
  EXPECT_EQ(linear_to_srgb(std::nanf("")), 0);
}

TEST(ProjectorColors, PaintOnlyIsBlackWhereUnpaintedAndThePaintElsewhere) {
  const Rgba8 own{120, 90, 60, 255}, paint{200, 30, 30, 255};
  const ProjectorColorOptions paint_only{ProjectorContent::paint_only, false};
  EXPECT_EQ(projector_color(own, own, paint_only), (Rgba8{0, 0, 0, 255}));
  EXPECT_EQ(projector_color(paint, own, paint_only), paint);
  const ProjectorColorOptions whole{ProjectorContent::whole_model, false};
  EXPECT_EQ(projector_color(own, own, whole), own);
  EXPECT_EQ(projector_color(paint, own, whole), paint);
  // Alpha is not paint: the projector gets opaque colours.
  EXPECT_EQ(projector_color(Rgba8{120, 90, 60, 10}, own, paint_only), (Rgba8{0, 0, 0, 255}));
}

TEST(ProjectorColors, CompensationMakesTheLitSurfaceShowThePaintWhereTheProjectorCanAndClampsElsewhere) {
  // A synthetic albedo (random per vertex, some channels dark) under random paint.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::size_t n = 4000;
  std::vector<Rgba8> own(n), paint(n), out(n);
  for (std::size_t i = 0; i < n; ++i) {
    own[i] = Rgba8{static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
                   static_cast<std::uint8_t>(byte(rng)), 255};
    paint[i] = i % 5 == 0 ? own[i]
                          : Rgba8{static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
                                  static_cast<std::uint8_t>(byte(rng)), 255};
  }
  projector_colors(paint, own, {ProjectorContent::paint_only, true}, out);
  std::size_t achievable = 0, clamped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 5 == 0) {
      EXPECT_EQ(out[i], (Rgba8{0, 0, 0, 255}));
      continue;
    }
    const std::uint8_t wanted[3] = {paint[i].r, paint[i].g, paint[i].b};
    const std::uint8_t albedo[3] = {own[i].r, own[i].g, own[i].b};
    const std::uint8_t light[3] = {out[i].r, out[i].g, out[i].b};
    for (int c = 0; c < 3; ++c) {
      const double w = srgb_to_linear(wanted[c]), a = srgb_to_linear(albedo[c]), l = srgb_to_linear(light[c]);
      if (w <= a && a > 0) {
        // The surface shows the paint, to the projector's byte (a step of the sRGB curve at l, times a).
        ++achievable;
        const double step = srgb_to_linear(static_cast<std::uint8_t>(std::min(255, light[c] + 1))) -
                            srgb_to_linear(static_cast<std::uint8_t>(std::max(0, light[c] - 1)));
        EXPECT_NEAR(a * l, w, a * step / 2 + 1e-6) << "vertex " << i << " channel " << c;
      } else if (w > 0) {
        // Wanted brighter than the surface can reflect: full light, the brightest it can show.
        ++clamped;
        EXPECT_EQ(light[c], 255) << "vertex " << i << " channel " << c;
      } else {
        EXPECT_EQ(light[c], 0);
      }
    }
  }
  EXPECT_GT(achievable, 3000u);
  EXPECT_GT(clamped, 3000u);

  // The whole model compensated: unpainted vertices are lit white (they show their own colour); on a white
  // surface compensation changes nothing.
  projector_colors(paint, own, {ProjectorContent::whole_model, true}, out);
  for (std::size_t i = 0; i < n; i += 5)
    if (own[i].r && own[i].g && own[i].b) EXPECT_EQ(out[i], (Rgba8{255, 255, 255, 255}));
  const Rgba8 white{255, 255, 255, 255};
  for (std::size_t i = 1; i < n; i += 97) EXPECT_EQ(projector_color(paint[i], white, {ProjectorContent::whole_model, true}), paint[i]);
}

TEST(ProjectorColors, VerticesBeyondTheScanCountAsPaintedAndSizesAreChecked) {
  const std::vector<Rgba8> colors{{10, 20, 30, 255}, {10, 20, 30, 255}, {50, 60, 70, 255}};
  const std::vector<Rgba8> own{{10, 20, 30, 255}};
  std::vector<Rgba8> out(3);
  projector_colors(colors, own, {ProjectorContent::paint_only, false}, out);
  EXPECT_EQ(out[0], (Rgba8{0, 0, 0, 255}));
  EXPECT_EQ(out[1], colors[1]);  // added by a displacement: painted
  EXPECT_EQ(out[2], colors[2]);
  std::vector<Rgba8> short_out(2);
  EXPECT_THROW(projector_colors(colors, own, {}, short_out), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::projector
