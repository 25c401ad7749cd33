#pragma once
// SCANPAINT_VOLUME: the 3D RGBA8 texture file that volume textures (paint/solid_texture.h) read.
//
//   SCANPAINT_VOLUME 1 <nx> <ny> <nz> rgba8\n
//   nx·ny·nz voxels of 4 bytes (R, G, B, A), x fastest, then y, then z:
//   voxel (x, y, z) starts at header_bytes + 4·(x + nx·(y + ny·z)).
//
// The header is one ASCII line: the magic word, version 1, three decimal sizes (1 to 65535 each, at most
// kMaxVolumeVoxels in all) and the sample type `rgba8`, separated by single spaces and ended by a single
// '\n'. Nothing may follow the voxels. Where the voxels sit in mesh space (voxel size, origin) is not part of
// the file: the brush places them (BRUSH.json texture "offset" and "scale").

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::io {

struct RgbaVolume {
  int nx = 0, ny = 0, nz = 0;
  //! nx·ny·nz voxels, x fastest.
  std::vector<Rgba8> voxels;
  const Rgba8& at(int x, int y, int z) const {
    return voxels[static_cast<std::size_t>(x) +
                  static_cast<std::size_t>(nx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * z)];
  }
};

//! Volumes above this many voxels (1 GiB) are refused before allocating.
inline constexpr std::uint64_t kMaxVolumeVoxels = std::uint64_t{1} << 28;
inline constexpr int kMaxVolumeSide = 65535;

//! Parses volume file bytes; `name` is used in messages only. Throws IoError naming it and the byte offset
//! for a bad header (magic, version, sizes, sample type), sizes out of range (refused before allocating),
//! fewer voxel bytes than the header promises, and bytes after the voxels.
RgbaVolume parse_volume(std::span<const char> bytes, const std::filesystem::path& name);
//! Reads and parses the file; throws as parse_volume, and IoError when it cannot be read.
RgbaVolume read_volume_file(const std::filesystem::path& path);
//! The file bytes of a volume. Throws InvalidInput when its sizes are out of range or disagree with its voxels.
std::vector<char> encode_volume(const RgbaVolume& volume);
//! Writes the volume atomically (no partial file). Throws as encode_volume, and IoError naming the path.
void write_volume_file(const RgbaVolume& volume, const std::filesystem::path& path);

}  // namespace scanpaint::io
