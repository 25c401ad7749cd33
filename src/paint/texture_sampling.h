#pragma once
// Shared by the volume and image textures (not a public header): weighted mixing of RGBA8 texels with
// premultiplied alpha, so that a transparent texel's colour never bleeds into its neighbours.

#include <cmath>
#include <cstdint>

#include "core/mesh.h"

namespace scanpaint::paint::detail {

//! The mix of n texels with weights summing to 1.
template <int N>
inline Rgba8 mix_texels(const Rgba8 (&texels)[N], const float (&weights)[N]) {
  float r = 0, g = 0, b = 0, a = 0;
  for (int i = 0; i < N; ++i) {
    const float wa = weights[i] * static_cast<float>(texels[i].a);
    r += wa * static_cast<float>(texels[i].r);
    g += wa * static_cast<float>(texels[i].g);
    b += wa * static_cast<float>(texels[i].b);
    a += wa;
  }
  if (!(a > 0.0f)) return {0, 0, 0, 0};
  const float inverse = 1.0f / a;
  const auto byte = [](float v) {
    return static_cast<std::uint8_t>(std::lround(v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v)));
  };
  return {byte(r * inverse), byte(g * inverse), byte(b * inverse), byte(a)};
}

//! Integer part (clamped far beyond any texture size, so that no float converts out of range) and
//! fraction of x.
inline std::int64_t split_coordinate(float x, float& fraction) {
  constexpr float limit = 4.0e18f;
  if (!(x >= -limit)) x = -limit;  // NaN too
  if (x > limit) x = limit;
  float f = std::floor(x);
  fraction = x - f;
  if (fraction >= 1.0f) {  // x just below an integer: x - floor(x) rounded up to 1
    f += 1.0f;
    fraction = 0.0f;
  }
  return static_cast<std::int64_t>(f);
}

}  // namespace scanpaint::paint::detail
