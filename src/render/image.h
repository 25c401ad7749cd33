#pragma once
// An RGBA8 image, top row first, and PNG output for renders and screenshots.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::render {

struct RgbaImage {
  int width = 0;
  int height = 0;
  //! width * height pixels, row by row from the top.
  std::vector<Rgba8> pixels;

  RgbaImage() = default;
  RgbaImage(int w, int h, Rgba8 fill = {0, 0, 0, 255});
  Rgba8& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  const Rgba8& at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
  bool empty() const { return pixels.empty(); }
};

//! PNG bytes of the image. Throws InvalidInput for an empty image.
std::vector<char> encode_png(const RgbaImage& image);
//! Writes the image as PNG atomically (no partial file). Throws IoError naming the path.
void write_png(const RgbaImage& image, const std::filesystem::path& path);
//! Reads a PNG (or any format stb_image reads) as RGBA8. Throws IoError naming the path.
RgbaImage read_image(const std::filesystem::path& path);

}  // namespace scanpaint::render
