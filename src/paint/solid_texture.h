#pragma once
// Solid (3D) textures indexed by vertex position (paper §4.3): the paint at a vertex depends on where the
// vertex is, never on its index. Procedural patterns (checkerboard, value noise, gradient noise, marble)
// and a volume read from a SCANPAINT_VOLUME file (io/volume_file.h). All are immutable after construction,
// so color_at is thread-safe, and deterministic: a pattern depends on its options only (the seed included),
// never on global state.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>

#include "core/mesh.h"
#include "io/volume_file.h"
#include "paint/color_source.h"

namespace scanpaint::paint {

enum class SolidPattern {
  //! Cubes of edge `scale`: even cells (floor(q.x) + floor(q.y) + floor(q.z) even) show colors[0], odd ones
  //! colors[1]. detail_length = scale.
  checker,
  //! Random values on a lattice of spacing `scale`, smoothly interpolated (quintic fade), in [0, 1).
  //! detail_length = scale / 2.
  value_noise,
  //! Perlin-style gradient noise on a lattice of spacing `scale`: 0 at lattice points, mapped from [-1, 1]
  //! to [0, 1]. detail_length = scale / 2.
  perlin,
  //! Bands `scale` wide across x, their edges turned by three octaves of gradient-noise turbulence:
  //! 0.5 + 0.5 sin(π (q.x + Σ_o |perlin(2^o q)| / 2^o)). detail_length = scale / 4.
  marble,
};

struct SolidTextureOptions {
  SolidPattern pattern = SolidPattern::checker;
  //! Feature size, mesh units (> 0): the checker cell, the noise lattice spacing, the marble band width.
  float scale = 1.0f;
  //! The pattern is evaluated at q = (position - offset) / scale, so the offset moves it by +offset.
  Vec3f offset = Vec3f::Zero();
  //! The paint where the pattern value is 0 and 1; values between mix them linearly (alpha too).
  std::array<Rgba8, 2> colors{Rgba8{0, 0, 0, 255}, Rgba8{255, 255, 255, 255}};
  //! Selects the noise (value noise, perlin, marble); the checkerboard ignores it.
  std::uint32_t seed = 0;
};

//! Lattice value noise at texture coordinates q, in [0, 1); at integer q it is the lattice value.
float value_noise(const Vec3f& q, std::uint32_t seed);
//! Perlin-style gradient noise at texture coordinates q, in [-1, 1]; exactly 0 at integer q.
float gradient_noise(const Vec3f& q, std::uint32_t seed);

class SolidTexture final : public ColorSource {
 public:
  //! Throws InvalidInput for a scale that is not positive and finite or a non-finite offset.
  explicit SolidTexture(const SolidTextureOptions& options);
  Rgba8 color_at(std::uint32_t vertex, const Vec3f& position) const override;
  float detail_length() const override;
  //! The pattern value at a position, in [0, 1]: 0 shows colors[0], 1 colors[1].
  float value_at(const Vec3f& position) const;
  const SolidTextureOptions& options() const { return options_; }

 private:
  SolidTextureOptions options_;
};

struct VolumeTextureOptions {
  //! Mesh position of the centre of voxel (0, 0, 0).
  Vec3f offset = Vec3f::Zero();
  //! Voxel edge, mesh units (> 0): voxel (x, y, z) is centred at offset + scale · (x, y, z).
  float scale = 1.0f;
  //! clamp: the volume fills the box of its voxels (half a voxel beyond the outer centres) and paints
  //! nothing outside it; tile: it repeats.
  TextureWrap wrap = TextureWrap::clamp;
  //! The file it was read from, kept for BRUSH.json; may be empty.
  std::filesystem::path path;
};

//! A volume of RGBA8 voxels sampled trilinearly (with premultiplied alpha) at each vertex position.
class VolumeTexture final : public ColorSource {
 public:
  //! Throws InvalidInput for a missing or empty volume, a scale that is not positive and finite or a
  //! non-finite offset.
  VolumeTexture(std::shared_ptr<const io::RgbaVolume> volume, const VolumeTextureOptions& options);
  Rgba8 color_at(std::uint32_t vertex, const Vec3f& position) const override;
  //! The voxel size.
  float detail_length() const override { return options_.scale; }
  const VolumeTextureOptions& options() const { return options_; }
  const io::RgbaVolume& volume() const { return *volume_; }

 private:
  std::shared_ptr<const io::RgbaVolume> volume_;
  VolumeTextureOptions options_;
};

}  // namespace scanpaint::paint
