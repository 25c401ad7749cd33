#include "app/brush_presets.h"

#include <cmath>
#include <string>

#include "core/errors.h"
#include "paint/solid_texture.h"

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

  // Solid textures in cells a brush radius wide, so that a stroke shows several; colours unlike the white of
  // an unpainted scan.
  paint::Brush checker;
  checker.shape.radius = 1.5f * r;
  paint::SolidTextureOptions cells;
  cells.pattern = paint::SolidPattern::checker;
  cells.scale = r / 2;
  cells.colors = {Rgba8{30, 30, 30, 255}, Rgba8{230, 190, 40, 255}};
  checker.source = std::make_shared<paint::SolidTexture>(cells);
  presets.push_back({"checkerboard", checker});

  paint::Brush marble;
  marble.shape.radius = 1.5f * r;
  paint::SolidTextureOptions veins;
  veins.pattern = paint::SolidPattern::marble;
  veins.scale = r;
  veins.colors = {Rgba8{90, 70, 60, 255}, Rgba8{235, 225, 205, 255}};
  veins.seed = 7;
  marble.source = std::make_shared<paint::SolidTexture>(veins);
  presets.push_back({"marble", marble});

  // The bumpy wolf's brush: each sample lifts the middle of the brush by a fiftieth of its radius, tapering
  // to nothing at its edge, and splits what stretches past a quarter of the radius.
  paint::Brush pull;
  pull.shape.radius = r;
  pull.filter.kind = paint::FilterKind::distance;
  pull.filter.falloff = paint::Falloff::smooth;
  pull.filter.alpha = 1.0f;
  pull.displace = paint::Displacement{r / 50, 1, r / 4};
  presets.push_back({"displace (pull)", pull});

  for (const BrushPreset& p : presets) paint::validate_brush(p.brush);
  return presets;
}

}  // namespace scanpaint::app
