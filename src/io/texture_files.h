#pragma once
// The image files textured meshes name (OBJ's map_Kd, a PLY's TextureFile, a glTF image): decoding them to
// Mesh::textures on reading, encoding textures as PNG on writing, and the names the writers give them.
// Internal to io/; not part of the library interface.

#include <bit>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh.h"
#include "io/mesh_io.h"

namespace scanpaint::io::texture_io {

//! Bit for bit the same texture coordinate (+0 and -0 differ: files keep what they were given).
inline bool same_uv(const Vec2f& a, const Vec2f& b) {
  return std::bit_cast<std::uint32_t>(a.x()) == std::bit_cast<std::uint32_t>(b.x()) &&
         std::bit_cast<std::uint32_t>(a.y()) == std::bit_cast<std::uint32_t>(b.y());
}

//! Hands a warning to options.warning, or writes it to stderr when there is none.
void warn(const ReadOptions& options, const std::string& message);

//! Decodes image bytes (PNG, JPEG, anything stb_image reads) as a texture named `texture_name`. Throws
//! IoError naming `where` when they are not an image.
Texture decode_texture(std::span<const char> bytes, std::string texture_name, const std::filesystem::path& where);

//! Reads the image a mesh file names, resolved against options.external_files. nullopt, with a warning
//! naming the image and the mesh file, when there is no folder to look in, the file is missing or
//! unreadable, or it does not decode.
std::optional<Texture> load_texture(std::string_view file_name, const ReadOptions& options,
                                    const std::filesystem::path& mesh_name);

//! The whole file, or nullopt (with a warning naming it) when it cannot be read.
std::optional<std::vector<char>> read_external_file(std::string_view file_name, const ReadOptions& options,
                                                    const std::filesystem::path& mesh_name, std::string_view what);

//! A 1x1 texture of one colour: what faces get whose image could not be read while others' could (the
//! material's Kd colour, documented in the README), or whose material names no image.
Texture flat_color_texture(std::string name, Rgba8 color = kDefaultColor);

//! The texture as a PNG file's bytes. Throws InvalidInput for an empty texture.
std::vector<char> encode_png(const Texture& texture);

//! Texture i's image as the OBJ and PLY writers name it beside a mesh written as `mesh_name`:
//! STEM_texture.png for a mesh with one texture, STEM_texture<i>.png with several (STEM: the mesh file's
//! name without its extension).
std::string texture_file_name(const std::filesystem::path& mesh_name, std::size_t index, std::size_t count);

//! The texture rows in reverse order (glTF keeps its texture coordinates and flips the image instead).
Texture flipped_rows(const Texture& texture);

}  // namespace scanpaint::io::texture_io
