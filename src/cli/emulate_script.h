#pragma once
// The hand script every `scanpaint emulate` device plays, from the options they share: --scan, --pairs,
// --strokes or --pivot (the first given), with --dwell, --stroke-speed and --lift-fraction.

#include "tracking/virtual_world.h"

namespace scanpaint::cli {

//! `o` has scan, pairs, strokes, pivot_s, dwell_s, stroke_speed and lift_fraction (each device's Options).
//! scan_point_s: how long each scan point is held (the device's time to report every sensor once).
template <class Options>
tracking::HandScript hand_script_from(const Options& o, double scan_point_s) {
  tracking::HandScript script;
  script.dwell_s = o.dwell_s;
  script.stroke_speed_in_s = o.stroke_speed;
  script.lift_fraction = o.lift_fraction;
  script.scan_point_s = scan_point_s;
  if (o.scan > 0) {
    script.kind = tracking::HandScript::Kind::scan;
    script.scan_count = o.scan;
  } else if (!o.pairs.empty()) {
    script.kind = tracking::HandScript::Kind::pairs;
    script.pair_vertices = o.pairs;
  } else if (!o.strokes.empty()) {
    script.kind = tracking::HandScript::Kind::strokes;
    script.strokes = tracking::read_strokes_csv(o.strokes);
  } else if (o.pivot_s > 0) {
    script.kind = tracking::HandScript::Kind::pivot;
    script.pivot_s = o.pivot_s;
  }
  return script;
}

}  // namespace scanpaint::cli
