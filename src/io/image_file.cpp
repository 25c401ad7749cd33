#include "io/image_file.h"

#include <stb_image.h>

#include <climits>
#include <cstring>
#include <string>

#include "core/errors.h"
#include "io/mapped_file.h"

namespace scanpaint::io {

static_assert(sizeof(Rgba8) == 4, "pixels are copied from stb as packed RGBA8");

ImageRgba8 decode_image(std::span<const char> bytes, const std::filesystem::path& name) {
  if (bytes.empty()) throw IoError(name, "cannot decode image: the file is empty");
  if (bytes.size() > static_cast<std::size_t>(INT_MAX))
    throw IoError(name, "cannot decode image: " + std::to_string(bytes.size()) + " bytes is more than stb reads");
  const auto* data = reinterpret_cast<const stbi_uc*>(bytes.data());
  const int size = static_cast<int>(bytes.size());
  int w = 0, h = 0, channels = 0;
  // The header alone first, so that an absurd size is refused before stb allocates for it.
  if (!stbi_info_from_memory(data, size, &w, &h, &channels))
    throw IoError(name, std::string("cannot decode image: ") + stbi_failure_reason());
  const std::uint64_t pixels = static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h);
  if (w <= 0 || h <= 0 || pixels > kMaxImagePixels)
    throw IoError(name, "image of " + std::to_string(w) + "x" + std::to_string(h) + " pixels is empty or larger than " +
                            std::to_string(kMaxImagePixels) + " pixels");
  stbi_uc* decoded = stbi_load_from_memory(data, size, &w, &h, &channels, 4);
  if (!decoded) throw IoError(name, std::string("cannot decode image: ") + stbi_failure_reason());
  ImageRgba8 image;
  image.width = w;
  image.height = h;
  image.pixels.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  std::memcpy(image.pixels.data(), decoded, image.pixels.size() * sizeof(Rgba8));
  stbi_image_free(decoded);
  return image;
}

ImageRgba8 read_image_file(const std::filesystem::path& path) {
  const MappedFile file(path);
  return decode_image(file.bytes(), path);
}

}  // namespace scanpaint::io
