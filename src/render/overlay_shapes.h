#pragma once
// Line geometry for the overlay: the brush volume at the tip, the stylus, sensor samples as crosses (paper
// plate 2). Everything in mesh coordinates, appended to an Overlay.

#include "render/renderer.h"

namespace scanpaint::render {

//! Three axis-aligned segments of length `size` centred on p.
void add_cross(Overlay& overlay, const Vec3f& p, float size, Rgba8 color);
//! Three great circles (XY, YZ, ZX planes) of the sphere.
void add_wire_sphere(Overlay& overlay, const Vec3f& center, float radius, Rgba8 color, int segments = 32);
//! A cylinder of the given radius whose axis runs from `base` along the unit `axis` for `length`: two rings
//! and four lines along it.
void add_wire_cylinder(Overlay& overlay, const Vec3f& base, const Vec3f& axis, float radius, float length,
                       Rgba8 color, int segments = 32);
//! A cone with its apex at `apex`, opening along the unit `axis` with the given half angle, cut at `length`.
void add_wire_cone(Overlay& overlay, const Vec3f& apex, const Vec3f& axis, float half_angle_rad, float length,
                   Rgba8 color, int segments = 32);
//! The stylus: a segment from the tip back against `direction` for `length`, with a small ring at the tip.
void add_stylus(Overlay& overlay, const Vec3f& tip, const Vec3f& direction, float length, Rgba8 color);
//! A segment.
void add_line(Overlay& overlay, const Vec3f& a, const Vec3f& b, Rgba8 color);

}  // namespace scanpaint::render
