#pragma once
// BRUSH.json: the paint engine's brush description, read by `scanpaint replay` and written into sessions.
//
//   {"shape": "cone", "angle_deg": 20, "height": 0.02, "color": [200, 30, 30, 255],
//    "filter": "distance", "falloff": "smooth", "alpha": 0.8, "fill": "volume", "occlusion": "visible"}
//   {"shape": "sphere", "radius": 0.01, "filter": "distance", "falloff": "smooth", "alpha": 1,
//    "displace": {"amount": 0.0005, "direction": "pull", "max_edge_length": 0.003}}
//
// Keys, all optional:
//   shape      "sphere" | "cylinder" | "cone"                       default "sphere"
//   radius     sphere and cylinder radius, mesh units, > 0          default reference_length / 50
//   length     cylinder length, mesh units, > 0                     default 2 · radius
//   angle_deg  cone half-angle, degrees, in (0, 90)                 default 30
//   height     cone height, mesh units, > 0                         default 3 · radius
//   color      [r, g, b] or [r, g, b, a], integers 0–255            default [255, 0, 0, 255]
//   filter     "over" | "blend" | "distance"                        default "over"
//   alpha      blend and distance alpha, in [0, 1]                  default 0.5
//   falloff    "linear" | "smooth" | "proportional" (filter.h)      default "linear"
//   fill       "flood" | "volume"                                   default "volume"
//   occlusion  "facing" | "visible" | "none"                        default "facing"
//   glue       true | false                                         default false
//   displace   the displacement brush (brush.h): moves the surface instead of painting it, e.g.
//                {"amount": 0.001, "direction": "pull", "max_edge_length": 0.004}
//              amount (> 0) and max_edge_length (> 0), mesh units, required; direction "pull" (towards
//              the stylus) | "push", default "pull"                default none (the brush paints)
//   refine     true | false: split triangles under the brush until the colour source's detail shows
//                                                                   default false
// reference_length is the size sizes default against; the CLI passes the mesh's bounding-box diagonal.

#include <filesystem>
#include <string>
#include <string_view>

#include "paint/brush.h"

namespace scanpaint::paint {

//! Parses BRUSH.json text; `name` is used in messages only. Throws IoError naming the file and the key for
//! an unknown key, a mistyped or out-of-range value, and the file and line for malformed JSON. Throws
//! InvalidInput when a size is left out and reference_length is not positive and finite.
Brush parse_brush_json(std::string_view text, const std::filesystem::path& name, float reference_length);
//! Reads and parses the file; throws as parse_brush_json, and IoError when it cannot be read.
Brush read_brush_file(const std::filesystem::path& path, float reference_length);
//! The JSON text of a brush, every key written. Throws InvalidInput when its colour source is not a
//! SolidColor or it paints other channels than colour (the file has no keys for those yet).
std::string brush_to_json(const Brush& brush);

}  // namespace scanpaint::paint
