#include "io/texture_files.h"

#include <stb_image_write.h>

#include <algorithm>
#include <iostream>
#include <system_error>

#include "core/errors.h"
#include "io/image_file.h"
#include "io/mapped_file.h"

namespace scanpaint::io::texture_io {

void warn(const ReadOptions& options, const std::string& message) {
  if (options.warning) {
    options.warning(message);
  } else {
    std::cerr << "scanpaint: warning: " << message << "\n";
  }
}

Texture decode_texture(std::span<const char> bytes, std::string texture_name, const std::filesystem::path& where) {
  ImageRgba8 image = decode_image(bytes, where);
  Texture texture;
  texture.name = std::move(texture_name);
  texture.width = image.width;
  texture.height = image.height;
  texture.texels = std::move(image.pixels);
  return texture;
}

namespace {

// Mesh files written on Windows name their images with backslashes.
std::filesystem::path resolve(std::string_view file_name, const std::filesystem::path& folder) {
  std::string portable(file_name);
  std::replace(portable.begin(), portable.end(), '\\', '/');
  const std::filesystem::path path(portable);
  return path.is_absolute() ? path : folder / path;
}

}  // namespace

std::optional<std::vector<char>> read_external_file(std::string_view file_name, const ReadOptions& options,
                                                    const std::filesystem::path& mesh_name, std::string_view what) {
  if (!options.external_files) {
    warn(options, mesh_name.string() + ": " + std::string(what) + " '" + std::string(file_name) +
                      "' not read (the mesh was read from memory with no folder for the files it names)");
    return std::nullopt;
  }
  const std::filesystem::path path = resolve(file_name, *options.external_files);
  try {
    const MappedFile file(path);
    const std::span<const char> bytes = file.bytes();
    return std::vector<char>(bytes.begin(), bytes.end());
  } catch (const std::exception& e) {
    warn(options, mesh_name.string() + ": " + std::string(what) + " '" + std::string(file_name) + "' (" +
                      path.string() + ") cannot be read: " + e.what());
    return std::nullopt;
  }
}

std::optional<Texture> load_texture(std::string_view file_name, const ReadOptions& options,
                                    const std::filesystem::path& mesh_name) {
  const std::optional<std::vector<char>> bytes = read_external_file(file_name, options, mesh_name, "texture image");
  if (!bytes) return std::nullopt;
  const std::filesystem::path where = options.external_files ? resolve(file_name, *options.external_files)
                                                             : std::filesystem::path(file_name);
  try {
    return decode_texture(*bytes, std::string(file_name), where);
  } catch (const IoError& e) {
    warn(options, mesh_name.string() + ": texture image '" + std::string(file_name) + "' left out: " + e.what());
    return std::nullopt;
  }
}

Texture flat_color_texture(std::string name, Rgba8 color) {
  Texture texture;
  texture.name = std::move(name);
  texture.width = 1;
  texture.height = 1;
  texture.texels = {color};
  return texture;
}

namespace {
void append_png_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<char>*>(context);
  const char* bytes = static_cast<const char*>(data);
  out->insert(out->end(), bytes, bytes + size);
}
}  // namespace

std::vector<char> encode_png(const Texture& texture) {
  if (texture.width <= 0 || texture.height <= 0 || texture.texels.size() != texture.texel_count())
    throw InvalidInput("cannot encode texture '" + texture.name + "' of " + std::to_string(texture.width) + "x" +
                       std::to_string(texture.height) + " with " + std::to_string(texture.texels.size()) +
                       " texels as PNG");
  std::vector<char> bytes;
  if (!stbi_write_png_to_func(append_png_bytes, &bytes, texture.width, texture.height, 4, texture.texels.data(),
                              texture.width * 4))
    throw InvalidInput("PNG encoding failed for texture '" + texture.name + "'");
  return bytes;
}

std::string texture_file_name(const std::filesystem::path& mesh_name, std::size_t index, std::size_t count) {
  const std::string stem = mesh_name.stem().string();
  return count == 1 ? stem + "_texture.png" : stem + "_texture" + std::to_string(index) + ".png";
}

Texture flipped_rows(const Texture& texture) {
  Texture out = texture;
  const auto w = static_cast<std::size_t>(texture.width);
  for (int y = 0; y < texture.height; ++y)
    std::copy_n(texture.texels.begin() + static_cast<std::ptrdiff_t>(w * static_cast<std::size_t>(y)), w,
                out.texels.begin() + static_cast<std::ptrdiff_t>(w * static_cast<std::size_t>(texture.height - 1 - y)));
  return out;
}

}  // namespace scanpaint::io::texture_io
