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
//   texture    an object (below) instead of color: the paint varies with the vertex position
//   channel    "color" | "specular" | "shininess", or a non-empty   default "color"
//              array of them (each at most once)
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
//
// channel: the colour channel takes the paint's RGB and composites its alpha; specular and shininess take the
// paint's luminance (Rec. 601, 0–255), so {"channel": "shininess", "color": [80, 80, 80]} moves shininess
// towards 80 (the Blinn-Phong exponent) and leaves colours and specular alone. With a texture, each vertex's
// coefficient follows the texture's luminance there.
//
// texture, one of (solid_texture.h, image_texture.h):
//   {"kind": "checker" | "noise" | "perlin" | "marble",
//    "scale": 0.01,                  required, > 0: checker cell, noise lattice spacing, marble band width
//    "offset": [0, 0, 0],            the pattern is evaluated at (position - offset) / scale
//    "colors": [[0, 0, 0, 255], [255, 255, 255, 255]],   the paint at pattern value 0 and 1 (the default)
//    "seed": 0}                      integer 0 to 2^32 - 1, selects the noise
//   {"kind": "volume", "path": "marble.vol",   a SCANPAINT_VOLUME file (io/volume_file.h), required
//    "scale": 0.001,                 required, > 0: voxel edge, mesh units
//    "offset": [0, 0, 0],            mesh position of the centre of voxel (0, 0, 0)
//    "wrap": "clamp" | "tile"}       default "clamp": nothing is painted outside the volume
//   {"kind": "image", "path": "orchid.png",    PNG or JPEG, required
//    "plane": {"origin": [0, 0, 0],  the image centre, mesh coordinates; default the origin
//              "rotation": [1, 0, 0, 0],       (w, x, y, z): image right = R·x, up = R·y, normal = R·z
//              or "normal": [0, 0, 1] with an optional "up": [0, 1, 0] (made perpendicular to the normal);
//              default the identity (the xy-plane, image up along +y)
//              "width": 0.1, "height": 0.1},   required, > 0: the image's size on the plane, mesh units
//    "wrap": "clamp" | "tile"}       default "clamp": outside the image nothing is painted (alpha 0)
// Relative paths are relative to the directory of the BRUSH.json file; the parsed brush holds them absolute.
// Only regular files are read. The image's alpha, like a colour's, scales the filter's alpha. color and
// texture are exclusive.

#include <filesystem>
#include <string>
#include <string_view>

#include "paint/brush.h"

namespace scanpaint::paint {

//! Parses BRUSH.json text; `name` is used in messages and to resolve relative texture paths (against its
//! directory). Reads the texture's image or volume file. Throws IoError naming the file and the key for an
//! unknown key, a mistyped or out-of-range value, a texture file that cannot be read or decoded (with that
//! file's own error), and the file and line for malformed JSON. Throws InvalidInput when a size is left out
//! and reference_length is not positive and finite.
Brush parse_brush_json(std::string_view text, const std::filesystem::path& name, float reference_length);
//! Reads and parses the file; throws as parse_brush_json, and IoError when it cannot be read.
Brush read_brush_file(const std::filesystem::path& path, float reference_length);
//! The JSON text of a brush, every key written (texture paths relative to `base_dir` when given, the
//! directory the text will be saved in; else as the texture holds them, absolute when parsed); parse_brush_json
//! reads it back to the same brush. Throws InvalidInput when its colour
//! source is not a SolidColor, SolidTexture, VolumeTexture or ImageTexture, when a texture has no file path,
//! or when it paints no channel.
std::string brush_to_json(const Brush& brush, const std::filesystem::path& base_dir = {});

}  // namespace scanpaint::paint
