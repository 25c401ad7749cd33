#pragma once
// Compositing filters (paper §4.3) and the arithmetic that lays paint over a vertex's value.
//
//   over      the paint replaces the value (alpha 1, scaled only by the paint's own alpha)
//   blend     alpha blending with a fixed alpha
//   distance  alpha from the vertex's distance d to the brush tip, t = d / reach (reach: the farthest point
//             of the brush volume from its tip):
//               linear        alpha * (1 - t)          paint thins linearly to nothing at the brush's edge
//               smooth        alpha * (1 - t²(3 - 2t)) the same with a smoothstep, no crease at the tip or edge
//               proportional  alpha * t                the paper's words taken literally ("alpha is
//                                                      proportional to the distance ... from the tip")

#include <cstdint>

#include "core/mesh.h"

namespace scanpaint::paint {

enum class FilterKind { over, blend, distance };
enum class Falloff { linear, smooth, proportional };

struct Filter {
  FilterKind kind = FilterKind::over;
  //! In [0, 1]; used by blend and distance.
  float alpha = 1.0f;
  //! Used by distance.
  Falloff falloff = Falloff::linear;
};

//! Throws InvalidInput when alpha is outside [0, 1] or NaN.
void validate_filter(const Filter& filter);

//! The filter's alpha in [0, 1] at a vertex `tip_distance` from the brush tip, for a brush of `reach`
//! (before the paint's own alpha). Distances beyond reach count as reach.
float filter_alpha(const Filter& filter, float tip_distance, float reach);

//! start + alpha · (target - start), rounded to the nearest byte. alpha in [0, 1].
std::uint8_t composite_byte(std::uint8_t start, std::uint8_t target, float alpha);
//! RGB move towards the paint's RGB by alpha; the alpha channel composites like Porter-Duff "over"
//! (a + alpha · (255 - a)), so opaque vertices stay opaque.
Rgba8 composite(Rgba8 start, Rgba8 paint, float alpha);
//! The paint's luminance (Rec. 601 weights, rounded), the value the lighting-coefficient channels receive.
std::uint8_t luminance(Rgba8 paint);

}  // namespace scanpaint::paint
