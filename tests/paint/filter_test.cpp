#include "paint/filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/errors.h"

namespace scanpaint::paint {
namespace {

TEST(Filter, CompositeByteEndsAreExact) {
  for (int s = 0; s < 256; ++s)
    for (int t = 0; t < 256; ++t) {
      const auto a = static_cast<std::uint8_t>(s), b = static_cast<std::uint8_t>(t);
      ASSERT_EQ(composite_byte(a, b, 0.0f), a);
      ASSERT_EQ(composite_byte(a, b, 1.0f), b);
    }
}

TEST(Filter, CompositeByteRoundsToNearest) {
  for (const float alpha : {0.1f, 0.25f, 0.3333f, 0.5f, 0.75f, 0.9f}) {
    for (int s = 0; s < 256; s += 3)
      for (int t = 0; t < 256; t += 5) {
        const double exact = s + static_cast<double>(alpha) * (t - s);
        if (std::abs(exact - std::floor(exact) - 0.5) < 1e-3) continue;  // a tie: either neighbour is fair
        ASSERT_EQ(composite_byte(static_cast<std::uint8_t>(s), static_cast<std::uint8_t>(t), alpha),
                  static_cast<int>(std::lround(exact)))
            << s << " -> " << t << " at " << alpha;
      }
  }
  EXPECT_EQ(composite_byte(0, 255, 0.5f), 128);  // 127.5 rounds up
  EXPECT_EQ(composite_byte(10, 20, 0.5f), 15);
}

TEST(Filter, CompositeMovesColourAndComposesAlphaLikeOver) {
  const Rgba8 start{200, 100, 0, 100}, paint{0, 100, 200, 7};
  const Rgba8 c = composite(start, paint, 0.25f);
  EXPECT_EQ(c.r, 150);
  EXPECT_EQ(c.g, 100);
  EXPECT_EQ(c.b, 50);
  EXPECT_EQ(c.a, 139);                                                        // 100 + 0.25 * (255 - 100) = 138.75
  EXPECT_EQ(composite(Rgba8{1, 2, 3, 255}, Rgba8{9, 9, 9, 0}, 0.6f).a, 255);  // opaque stays opaque
}

TEST(Filter, AlphaOfEachFilter) {
  Filter over;
  EXPECT_EQ(filter_alpha(over, 0.3f, 1.0f), 1.0f);
  Filter blend{FilterKind::blend, 0.4f, Falloff::linear};
  EXPECT_EQ(filter_alpha(blend, 0.0f, 1.0f), 0.4f);
  EXPECT_EQ(filter_alpha(blend, 5.0f, 1.0f), 0.4f);

  Filter linear{FilterKind::distance, 0.8f, Falloff::linear};
  EXPECT_FLOAT_EQ(filter_alpha(linear, 0.0f, 2.0f), 0.8f);
  EXPECT_FLOAT_EQ(filter_alpha(linear, 0.5f, 2.0f), 0.6f);
  EXPECT_FLOAT_EQ(filter_alpha(linear, 2.0f, 2.0f), 0.0f);
  EXPECT_FLOAT_EQ(filter_alpha(linear, 3.0f, 2.0f), 0.0f);

  Filter smooth{FilterKind::distance, 1.0f, Falloff::smooth};
  EXPECT_FLOAT_EQ(filter_alpha(smooth, 0.0f, 1.0f), 1.0f);
  EXPECT_FLOAT_EQ(filter_alpha(smooth, 0.5f, 1.0f), 0.5f);
  EXPECT_FLOAT_EQ(filter_alpha(smooth, 0.25f, 1.0f), 1.0f - (3 * 0.0625f - 2 * 0.015625f));
  EXPECT_FLOAT_EQ(filter_alpha(smooth, 1.0f, 1.0f), 0.0f);
  // Smooth has zero slope at both ends, linear does not.
  EXPECT_NEAR(filter_alpha(smooth, 1e-3f, 1.0f), 1.0f, 1e-5f);
  EXPECT_NEAR(filter_alpha(linear, 1e-3f, 1.0f), 0.8f - 0.8e-3f, 1e-6f);

  Filter proportional{FilterKind::distance, 0.5f, Falloff::proportional};
  EXPECT_FLOAT_EQ(filter_alpha(proportional, 0.0f, 4.0f), 0.0f);
  EXPECT_FLOAT_EQ(filter_alpha(proportional, 1.0f, 4.0f), 0.125f);
  EXPECT_FLOAT_EQ(filter_alpha(proportional, 4.0f, 4.0f), 0.5f);
}

TEST(Filter, Luminance) {
  EXPECT_EQ(luminance({255, 255, 255, 255}), 255);
  EXPECT_EQ(luminance({0, 0, 0, 255}), 0);
  EXPECT_EQ(luminance({255, 0, 0, 255}), 76);
  EXPECT_EQ(luminance({0, 255, 0, 255}), 150);
  for (int g = 0; g < 256; ++g) {
    const auto b = static_cast<std::uint8_t>(g);
    ASSERT_EQ(luminance({b, b, b, 0}), b);
  }
}

TEST(Filter, ValidationNamesAlpha) {
  Filter f;
  f.alpha = 1.5f;
  EXPECT_THROW(validate_filter(f), InvalidInput);
  f.alpha = -0.01f;
  EXPECT_THROW(validate_filter(f), InvalidInput);
  f.alpha = std::numeric_limits<float>::quiet_NaN();
  try {
    validate_filter(f);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("alpha"), std::string::npos);
  }
  f.alpha = 0.0f;
  EXPECT_NO_THROW(validate_filter(f));
}

}  // namespace
}  // namespace scanpaint::paint
