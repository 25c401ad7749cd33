#include "io/image_file.h"

#include <gtest/gtest.h>
#include <stb_image_write.h>

#include <fstream>
#include <vector>

#include "core/errors.h"
#include "expect_io_error.h"
#include "support/temp_dir.h"

namespace scanpaint::io {
namespace {

void append(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<char>*>(context);
  out->insert(out->end(), static_cast<const char*>(data), static_cast<const char*>(data) + size);
}

// PNG bytes of w x h pixels of `channels` bytes each, written by stb_image_write (not by the code under test).
std::vector<char> png(int w, int h, int channels, const std::vector<std::uint8_t>& pixels) {
  std::vector<char> bytes;
  EXPECT_TRUE(stbi_write_png_to_func(append, &bytes, w, h, channels, pixels.data(), w * channels));
  return bytes;
}

void save(const std::filesystem::path& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(ImageFile, DecodesRgbaPngExactly) {
  // 3 x 2, top row first: every pixel different, alpha too.
  const std::vector<std::uint8_t> pixels = {255, 0,  0,  255, 0,  255, 0,  128, 0,  0,   255, 0,
                                            10,  20, 30, 40,  50, 60,  70, 80,  90, 100, 110, 120};
  const ImageRgba8 image = decode_image(png(3, 2, 4, pixels), "a.png");
  ASSERT_EQ(image.width, 3);
  ASSERT_EQ(image.height, 2);
  EXPECT_EQ(image.at(0, 0), (Rgba8{255, 0, 0, 255}));
  EXPECT_EQ(image.at(1, 0), (Rgba8{0, 255, 0, 128}));
  EXPECT_EQ(image.at(2, 0), (Rgba8{0, 0, 255, 0}));
  EXPECT_EQ(image.at(0, 1), (Rgba8{10, 20, 30, 40}));
  EXPECT_EQ(image.at(2, 1), (Rgba8{90, 100, 110, 120}));
}

TEST(ImageFile, RgbAndGreyGetOpaqueAlpha) {
  const ImageRgba8 rgb = decode_image(png(2, 1, 3, {1, 2, 3, 4, 5, 6}), "rgb.png");
  EXPECT_EQ(rgb.at(0, 0), (Rgba8{1, 2, 3, 255}));
  EXPECT_EQ(rgb.at(1, 0), (Rgba8{4, 5, 6, 255}));
  const ImageRgba8 grey = decode_image(png(1, 1, 1, {77}), "g.png");
  EXPECT_EQ(grey.at(0, 0), (Rgba8{77, 77, 77, 255}));
}

TEST(ImageFile, ReadsJpegFromDisk) {
  // A flat 16 x 16 JPEG decodes to (nearly) its colour.
  std::vector<std::uint8_t> pixels;
  for (int i = 0; i < 256; ++i) pixels.insert(pixels.end(), {200, 100, 50});
  std::vector<char> bytes;
  ASSERT_TRUE(stbi_write_jpg_to_func(append, &bytes, 16, 16, 3, pixels.data(), 95));
  test::TempDir dir;
  save(dir / "flat.jpg", bytes);
  const ImageRgba8 image = read_image_file(dir / "flat.jpg");
  ASSERT_EQ(image.width, 16);
  ASSERT_EQ(image.height, 16);
  for (const Rgba8& c : image.pixels) {
    ASSERT_NEAR(c.r, 200, 4);
    ASSERT_NEAR(c.g, 100, 4);
    ASSERT_NEAR(c.b, 50, 4);
    ASSERT_EQ(c.a, 255);
  }
}

TEST(ImageFile, BadFilesGiveErrorsNamingThem) {
  test::TempDir dir;
  EXPECT_IO_ERROR(read_image_file(dir / "none.png"), "none.png", "cannot open");
  save(dir / "empty.png", {});
  EXPECT_IO_ERROR(read_image_file(dir / "empty.png"), "empty.png", "empty");
  save(dir / "text.png", {'h', 'e', 'l', 'l', 'o', ' ', 'p', 'n', 'g'});
  EXPECT_IO_ERROR(read_image_file(dir / "text.png"), "text.png", "cannot decode image");
  std::vector<std::uint8_t> pixels(64 * 64 * 4, 7);
  std::vector<char> bytes = png(64, 64, 4, pixels);
  bytes.resize(bytes.size() / 2);
  EXPECT_IO_ERROR(decode_image(bytes, "half.png"), "half.png", "cannot decode image");
}

TEST(ImageFile, HugeImagesAreRefusedFromTheHeader) {
  // A grey PNG whose IHDR claims 32768 x 32768 pixels (2^30; stb_image itself would allow it for one
  // channel): refused before any pixel is allocated.
  std::vector<char> bytes = png(1, 1, 1, {0});
  // IHDR data starts at byte 16: width, height as big-endian 32-bit.
  const char size[4] = {0, 0, static_cast<char>(0x80), 0};
  for (int k = 0; k < 4; ++k) bytes[16 + k] = bytes[20 + k] = size[k];
  EXPECT_IO_ERROR(decode_image(bytes, "huge.png"), "huge.png", "32768x32768", "larger than");
}

}  // namespace
}  // namespace scanpaint::io
