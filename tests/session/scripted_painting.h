#pragma once
// A deterministic painting session used by the kill driver and by the tests that compare with it: strokes
// of 20 samples spiralling over an icosphere, a new colour per stroke, every third stroke painting the
// specular coefficient too (so the coefficient array appears mid-session), and an undo after every fourth
// stroke.

#include <cmath>
#include <functional>
#include <memory>

#include "paint/brush.h"
#include "paint/brush_volume.h"
#include "session/session.h"
#include "support/test_meshes.h"

namespace scanpaint::session::test {

inline constexpr int kSamplesPerStroke = 20;

inline Mesh script_mesh() { return scanpaint::test::icosphere(3); }

inline paint::Brush script_brush(int stroke) {
  paint::Brush brush;
  brush.shape.radius = 0.18f;
  brush.filter.kind = paint::FilterKind::distance;
  brush.filter.alpha = 0.7f;
  brush.channels.specular = stroke % 3 == 2;
  brush.source = std::make_shared<paint::SolidColor>(
      Rgba8{static_cast<std::uint8_t>(40 * stroke), static_cast<std::uint8_t>(255 - 30 * stroke), 90, 255});
  return brush;
}

inline paint::BrushPose script_pose(int sample) {
  const double t = 0.045 * sample;
  const Vec3f on_sphere(static_cast<float>(std::cos(t) * std::cos(0.3 * t)),
                        static_cast<float>(std::sin(t) * std::cos(0.3 * t)), static_cast<float>(std::sin(0.3 * t)));
  return paint::BrushPose::pointing(1.05f * on_sphere, -on_sphere);
}

//! Sample `i` of the script, applied to the session (brush changes and undos happen at stroke starts).
//! `after_edit` (may be empty) is called after each change before the sample's paint (the undo, the brush
//! change): states a kill may leave that are none of the per-sample ones.
inline void script_step(Session& session, int i, const std::function<void()>& after_edit = {}) {
  if (i % kSamplesPerStroke == 0) {
    const int stroke = i / kSamplesPerStroke;
    session.end_stroke();
    if (stroke > 0 && stroke % 4 == 0) {
      session.undo();
      if (after_edit) after_edit();
    }
    session.set_brush(script_brush(stroke));
    if (after_edit) after_edit();
  }
  session.paint(script_pose(i));
}

}  // namespace scanpaint::session::test
