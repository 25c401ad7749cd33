#pragma once
// Images in: PNG and JPEG (and the other formats stb_image reads) decoded to RGBA8, for image textures
// (paint/) and the renderer's reference images (render/). Output stays in render/ (encode_png).

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::io {

struct ImageRgba8 {
  int width = 0;
  int height = 0;
  //! width * height pixels, row by row from the top; alpha 255 where the file has none.
  std::vector<Rgba8> pixels;
  const Rgba8& at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

//! Images above this many pixels (1 GiB of RGBA8) are refused before decoding.
inline constexpr std::uint64_t kMaxImagePixels = std::uint64_t{1} << 28;

//! Decodes image file bytes; `name` is used in messages only. Throws IoError naming it for bytes that are
//! not an image stb_image reads (truncated, garbled, unknown format; with stb's reason) and for an image
//! larger than kMaxImagePixels (refused before its pixels are allocated).
ImageRgba8 decode_image(std::span<const char> bytes, const std::filesystem::path& name);
//! Reads and decodes the file; throws as decode_image, and IoError when it cannot be read.
ImageRgba8 read_image_file(const std::filesystem::path& path);

}  // namespace scanpaint::io
