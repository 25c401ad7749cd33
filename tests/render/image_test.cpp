#include "render/image.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/errors.h"
#include "support/temp_dir.h"

namespace scanpaint::render {
namespace {

TEST(Image, PngRoundTripKeepsEveryPixel) {
  RgbaImage image(7, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x)
      image.at(x, y) = {static_cast<std::uint8_t>(30 * x), static_cast<std::uint8_t>(40 * y),
                        static_cast<std::uint8_t>(x * y), static_cast<std::uint8_t>(255 - x)};
  test::TempDir dir;
  write_png(image, dir / "a.png");
  const RgbaImage back = read_image(dir / "a.png");
  ASSERT_EQ(back.width, 7);
  ASSERT_EQ(back.height, 5);
  EXPECT_EQ(back.pixels, image.pixels);
}

TEST(Image, ErrorsNameTheFile) {
  test::TempDir dir;
  EXPECT_THROW(encode_png(RgbaImage{}), InvalidInput);
  EXPECT_THROW(write_png(RgbaImage(2, 2), dir / "missing" / "a.png"), IoError);
  std::ofstream(dir / "bad.png") << "not a png";
  try {
    read_image(dir / "bad.png");
    FAIL() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.png"), std::string::npos);
  }
}

}  // namespace
}  // namespace scanpaint::render
