#pragma once
// What the projector casts on each vertex of the object. The surface under the projector shows, per colour
// channel in linear light, its own colour (albedo) times the light it receives; scanpaint models that and
// nothing else (no ambient light, no inter-reflection, a projector whose output is sRGB).
//
//   paint only   vertices whose colour is still the scan's (unpainted) get black: the real object shows its
//                own colour there; painted vertices get the paint's colour.
//   whole model  every vertex gets its colour (the scan's or the paint).
//   compensate   the colour cast is the wanted one divided by the object's own colour (where the scan gives
//                one), in linear light, clamped to what the projector can give (0..1), so that a painted red
//                on a green part of the object looks red rather than dark; on an unpainted vertex of the whole
//                model the wanted colour is the scan's, so the light is white.
//
// "The object's own colour" is the mesh's colour before any paint (the scan's vertex colours; white for a scan
// without colours, for which compensation changes nothing).

#include <cstdint>
#include <span>

#include "core/mesh.h"

namespace scanpaint::projector {

enum class ProjectorContent : std::uint8_t { paint_only, whole_model };

struct ProjectorColorOptions {
  ProjectorContent content = ProjectorContent::paint_only;
  bool compensate = false;
};

//! The sRGB transfer function and its inverse (IEC 61966-2-1), bytes to linear 0..1 and back (rounded).
float srgb_to_linear(std::uint8_t value);
std::uint8_t linear_to_srgb(float linear);

//! The colour to cast on a vertex whose current colour is `color` and whose own (unpainted) colour is `own`.
//! Alpha is 255.
Rgba8 projector_color(Rgba8 color, Rgba8 own, const ProjectorColorOptions& options);

//! projector_color for vertices [0, colors.size()) into out (same size); `own` may be shorter than colors
//! (vertices added by displacement after the scan's): those count as painted, with a white own colour.
//! Throws InvalidInput when out's size differs from colors'.
void projector_colors(std::span<const Rgba8> colors, std::span<const Rgba8> own, const ProjectorColorOptions& options,
                      std::span<Rgba8> out);

}  // namespace scanpaint::projector
