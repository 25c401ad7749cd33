#pragma once
// Packing charts into one texture: each chart turned to its minimal-area bounding rectangle, the rectangles
// (with a gutter) placed by a bottom-left skyline packer.

#include <vector>

#include <Eigen/Core>

namespace scanpaint::atlas {

//! Angle (radians) that turns the points so that their axis-aligned bounding box has the least area (a
//! side of the box lies along an edge of their convex hull).
double minimal_box_angle(const std::vector<Eigen::Vector2d>& points);

struct PackRect {
  int width = 0;
  int height = 0;
};
struct PackPlacement {
  int x = 0;
  int y = 0;           //!< from the bottom
  bool rotated = false;  //!< turned a quarter (the rectangle occupies height x width)
};
struct PackResult {
  std::vector<PackPlacement> placements;
  int width = 0;   //!< the used width (at most the strip's)
  int height = 0;
};

//! Places the rectangles without overlap in a strip of the given width (at least the widest rectangle),
//! tallest first, each at the lowest position the skyline allows (turned a quarter when that is lower).
PackResult skyline_pack(const std::vector<PackRect>& rects, int strip_width);

//! Tries a few strip widths around the square root of the total area and keeps the packing of least area.
PackResult pack_rectangles(const std::vector<PackRect>& rects);

}  // namespace scanpaint::atlas
