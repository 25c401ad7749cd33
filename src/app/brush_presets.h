#pragma once
// Named brushes sized for the mesh at hand, and the user's own presets saved as BRUSH.json files.

#include <string>
#include <vector>

#include "paint/brush.h"

namespace scanpaint::app {

struct BrushPreset {
  std::string name;
  paint::Brush brush;
};

//! The built-in presets for a mesh of this bounding-box diagonal: fine sphere, broad sphere, cylinder
//! filler, airbrush cone (distance filter), soft blend, a gloss brush that paints the specular
//! coefficient, a checkerboard and a marble solid texture, and a displacement brush that pulls the surface. Throws
//! InvalidInput unless the diagonal is positive and finite.
std::vector<BrushPreset> builtin_presets(float diagonal);

}  // namespace scanpaint::app
