#include "render/image.h"

#include <stb_image_write.h>

#include <string>
#include <utility>

#include "core/errors.h"
#include "io/byte_sink.h"
#include "io/image_file.h"

namespace scanpaint::render {

static_assert(sizeof(Rgba8) == 4, "pixels are handed to stb and GL as packed RGBA8");

RgbaImage::RgbaImage(int w, int h, Rgba8 fill) : width(w), height(h) {
  if (w < 0 || h < 0) throw InvalidInput("image size " + std::to_string(w) + "x" + std::to_string(h) + " is negative");
  pixels.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), fill);
}

namespace {
void append_to_vector(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<char>*>(context);
  const char* bytes = static_cast<const char*>(data);
  out->insert(out->end(), bytes, bytes + size);
}
}  // namespace

std::vector<char> encode_png(const RgbaImage& image) {
  if (image.empty() || image.width <= 0 || image.height <= 0) throw InvalidInput("cannot encode an empty image as PNG");
  SCANPAINT_CHECK(image.pixels.size() == static_cast<std::size_t>(image.width) * image.height,
                  "image pixel count does not match its size");
  std::vector<char> bytes;
  const int ok = stbi_write_png_to_func(append_to_vector, &bytes, image.width, image.height, 4, image.pixels.data(),
                                        image.width * 4);
  if (!ok)
    throw InvalidInput("PNG encoding failed for a " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                       " image");
  return bytes;
}

void write_png(const RgbaImage& image, const std::filesystem::path& path) {
  const std::vector<char> bytes = encode_png(image);
  io::AtomicFile file(path);
  file.write(bytes.data(), bytes.size());
  file.commit();
}

RgbaImage read_image(const std::filesystem::path& path) {
  io::ImageRgba8 decoded = io::read_image_file(path);
  RgbaImage image;
  image.width = decoded.width;
  image.height = decoded.height;
  image.pixels = std::move(decoded.pixels);
  return image;
}

}  // namespace scanpaint::render
