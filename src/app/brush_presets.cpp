#include "app/brush_presets.h"

#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint::app {

std::vector<BrushPreset> builtin_presets(float diagonal) {
  if (!(diagonal > 0) || !std::isfinite(diagonal))
    throw InvalidInput("brush presets need a positive mesh size, got " + std::to_string(diagonal));
  const float r = diagonal / 50.0f;
  auto solid = [](Rgba8 c) { return std::make_shared<paint::SolidColor>(c); };
  std::vector<BrushPreset> presets;

  paint::Brush fine;
  fine.shape.radius = r / 3;
  fine.source = solid({20, 20, 20, 255});
  presets.push_back({"fine sphere", fine});

  paint::Brush broad;
  broad.shape.radius = 2 * r;
  broad.source = solid({200, 40, 40, 255});
  presets.push_back({"broad sphere", broad});

  paint::Brush filler;
  filler.shape.kind = paint::BrushShapeKind::cylinder;
  filler.shape.radius = 1.5f * r;
  filler.shape.length = 4 * r;
  filler.source = solid({40, 90, 200, 255});
  presets.push_back({"cylinder filler", filler});

  paint::Brush airbrush;
  airbrush.shape.kind = paint::BrushShapeKind::cone;
  airbrush.shape.angle_deg = 20;
  airbrush.shape.height = 6 * r;
  airbrush.filter.kind = paint::FilterKind::distance;
  airbrush.filter.falloff = paint::Falloff::smooth;
  airbrush.filter.alpha = 0.6f;
  airbrush.source = solid({250, 180, 30, 255});
  presets.push_back({"airbrush cone", airbrush});

  paint::Brush blend;
  blend.shape.radius = r;
  blend.filter.kind = paint::FilterKind::blend;
  blend.filter.alpha = 0.3f;
  blend.source = solid({60, 160, 60, 255});
  presets.push_back({"soft blend", blend});

  paint::Brush gloss;
  gloss.shape.radius = r;
  gloss.channels.color = false;
  gloss.channels.specular = true;
  gloss.source = solid({255, 255, 255, 255});
  presets.push_back({"gloss (specular)", gloss});

  for (const BrushPreset& p : presets) paint::validate_brush(p.brush);
  return presets;
}

}  // namespace scanpaint::app
