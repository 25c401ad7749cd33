#include "paint/solid_texture.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "core/errors.h"
#include "paint/texture_sampling.h"

namespace scanpaint::paint {
namespace {

using detail::split_coordinate;

// A lattice point's hash: a linear mix of its coordinates and the seed, finished with MurmurHash3's 32-bit
// finalizer so that neighbouring points get unrelated bits.
std::uint32_t lattice_hash(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t seed) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 0x8da6b343u + static_cast<std::uint32_t>(y) * 0xd8163841u +
                    static_cast<std::uint32_t>(z) * 0xcb1ab31fu + seed * 0x9e3779b9u;
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

// 6t⁵ - 15t⁴ + 10t³: zero first and second derivatives at the lattice, so the noise is smooth across cells.
float fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

float lerp(float a, float b, float t) { return a + t * (b - a); }

// The dot product of (x, y, z) with one of the twelve cube-edge directions (four repeated to make sixteen),
// chosen by the low bits of h.
float gradient_dot(std::uint32_t h, float x, float y, float z) {
  const std::uint32_t k = h & 15u;
  const float u = k < 8 ? x : y;
  const float v = k < 4 ? y : (k == 12 || k == 14 ? x : z);
  return ((k & 1u) ? -u : u) + ((k & 2u) ? -v : v);
}

struct Cell {
  std::int64_t i[3];
  float f[3];
};

Cell cell_of(const Vec3f& q) {
  Cell c;
  for (int k = 0; k < 3; ++k) c.i[k] = split_coordinate(q[k], c.f[k]);
  return c;
}

// Trilinear interpolation of a function of the eight corners with faded weights.
template <class CornerValue>
float interpolate_corners(const Cell& c, CornerValue value) {
  const float u = fade(c.f[0]), v = fade(c.f[1]), w = fade(c.f[2]);
  float x[2][2];
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy) x[dz][dy] = lerp(value(0, dy, dz), value(1, dy, dz), u);
  return lerp(lerp(x[0][0], x[0][1], v), lerp(x[1][0], x[1][1], v), w);
}

float clamp01(float t) { return t > 0.0f ? (t < 1.0f ? t : 1.0f) : 0.0f; }  // NaN → 0

std::uint8_t mix_byte(std::uint8_t a, std::uint8_t b, float t) {
  return static_cast<std::uint8_t>(std::lround(static_cast<float>(a) + t * (static_cast<float>(b) - a)));
}

void check_placement(float scale, const Vec3f& offset, const char* what) {
  if (!(scale > 0.0f) || !std::isfinite(scale))
    throw InvalidInput(std::string(what) + " scale must be positive and finite, got " + std::to_string(scale));
  if (!offset.allFinite()) throw InvalidInput(std::string(what) + " offset must be finite");
}

}  // namespace

float value_noise(const Vec3f& q, std::uint32_t seed) {
  const Cell c = cell_of(q);
  return interpolate_corners(c, [&](int dx, int dy, int dz) {
    return static_cast<float>(lattice_hash(c.i[0] + dx, c.i[1] + dy, c.i[2] + dz, seed) >> 8) * 0x1p-24f;
  });
}

float gradient_noise(const Vec3f& q, std::uint32_t seed) {
  const Cell c = cell_of(q);
  const float n = interpolate_corners(c, [&](int dx, int dy, int dz) {
    return gradient_dot(lattice_hash(c.i[0] + dx, c.i[1] + dy, c.i[2] + dz, seed), c.f[0] - static_cast<float>(dx),
                        c.f[1] - static_cast<float>(dy), c.f[2] - static_cast<float>(dz));
  });
  return std::clamp(n, -1.0f, 1.0f);
}

SolidTexture::SolidTexture(const SolidTextureOptions& options) : options_(options) {
  check_placement(options.scale, options.offset, "solid texture");
}

float SolidTexture::value_at(const Vec3f& position) const {
  const Vec3f q = (position - options_.offset) / options_.scale;
  switch (options_.pattern) {
    case SolidPattern::checker: {
      const Cell c = cell_of(q);
      return static_cast<float>((c.i[0] + c.i[1] + c.i[2]) & 1);
    }
    case SolidPattern::value_noise:
      return value_noise(q, options_.seed);
    case SolidPattern::perlin:
      return clamp01(0.5f + 0.5f * gradient_noise(q, options_.seed));
    case SolidPattern::marble: {
      float turbulence = 0.0f, amplitude = 1.0f;
      Vec3f octave = q;
      for (std::uint32_t o = 0; o < 3; ++o) {
        turbulence += amplitude * std::abs(gradient_noise(octave, options_.seed + o));
        octave *= 2.0f;
        amplitude *= 0.5f;
      }
      return clamp01(0.5f + 0.5f * std::sin(std::numbers::pi_v<float> * (q.x() + turbulence)));
    }
  }
  return 0.0f;
}

Rgba8 SolidTexture::color_at(std::uint32_t, const Vec3f& position) const {
  const float t = value_at(position);
  const Rgba8 a = options_.colors[0], b = options_.colors[1];
  if (t == 0.0f) return a;
  if (t == 1.0f) return b;
  return {mix_byte(a.r, b.r, t), mix_byte(a.g, b.g, t), mix_byte(a.b, b.b, t), mix_byte(a.a, b.a, t)};
}

float SolidTexture::detail_length() const {
  switch (options_.pattern) {
    case SolidPattern::checker:
      return options_.scale;
    case SolidPattern::value_noise:
    case SolidPattern::perlin:
      return 0.5f * options_.scale;
    case SolidPattern::marble:
      return 0.25f * options_.scale;
  }
  return options_.scale;
}

VolumeTexture::VolumeTexture(std::shared_ptr<const io::RgbaVolume> volume, const VolumeTextureOptions& options)
    : volume_(std::move(volume)), options_(options) {
  if (!volume_ || volume_->nx < 1 || volume_->ny < 1 || volume_->nz < 1 ||
      volume_->voxels.size() != static_cast<std::size_t>(volume_->nx) * volume_->ny * volume_->nz)
    throw InvalidInput("volume texture: no volume, or its size disagrees with its voxels");
  check_placement(options.scale, options.offset, "volume texture");
}

Rgba8 VolumeTexture::color_at(std::uint32_t, const Vec3f& position) const {
  const io::RgbaVolume& v = *volume_;
  const Vec3f q = (position - options_.offset) / options_.scale;
  const int size[3] = {v.nx, v.ny, v.nz};
  int lo[3], hi[3];
  float f[3];
  for (int k = 0; k < 3; ++k) {
    const std::int64_t n = size[k];
    float x = q[k];
    if (options_.wrap == TextureWrap::clamp) {
      if (!(x >= -0.5f && x <= static_cast<float>(n) - 0.5f)) return {0, 0, 0, 0};
      x = std::clamp(x, 0.0f, static_cast<float>(n - 1));
      const std::int64_t i = split_coordinate(x, f[k]);
      lo[k] = static_cast<int>(i);
      hi[k] = static_cast<int>(std::min(i + 1, n - 1));
    } else {
      std::int64_t i = split_coordinate(x, f[k]) % n;
      if (i < 0) i += n;
      lo[k] = static_cast<int>(i);
      hi[k] = static_cast<int>((i + 1) % n);
    }
  }
  Rgba8 texels[8];
  float weights[8];
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    texels[c] = v.at(dx ? hi[0] : lo[0], dy ? hi[1] : lo[1], dz ? hi[2] : lo[2]);
    weights[c] = (dx ? f[0] : 1.0f - f[0]) * (dy ? f[1] : 1.0f - f[1]) * (dz ? f[2] : 1.0f - f[2]);
  }
  return detail::mix_texels(texels, weights);
}

}  // namespace scanpaint::paint
