#pragma once
// A brush: its volume, how paint finds the vertices in it (fill), which of them it may reach (occlusion),
// what paint it lays down (colour source, channels) and how (filter), and whether its tip is glued to the
// surface (paper §4.4).

#include <memory>

#include "paint/brush_volume.h"
#include "paint/color_source.h"
#include "paint/filter.h"

namespace scanpaint::paint {

enum class Fill {
  //! Breadth-first over mesh edges from the seed (the in-volume vertex nearest the brush ray) through
  //! vertices inside the swept volume: the paper's method. Misses surface inside the volume that is not
  //! connected to the seed within it (the far wall of Fig. 5A).
  flood,
  //! Every vertex inside the swept volume, found through the voxel hash (the paper's answer to Fig. 5A).
  volume,
};

enum class Occlusion {
  //! The vertex normal faces the brush: normal · direction < 0 (the paper's test; Fig. 5B fools it).
  facing,
  //! facing, and the segment from the brush tip to the vertex is not blocked by the mesh (the paper's
  //! "correct solution", with Embree occlusion rays). Hits within a quarter of the mean edge length of
  //! either end are ignored, so a vertex does not shadow itself and a glued tip does not either. The tip
  //! is that of the governing pose of the sweep (the containing pose nearest the vertex).
  visible,
  //! Every vertex in the volume, front or back: painting through on purpose.
  none,
};

struct Brush {
  BrushShape shape;
  Fill fill = Fill::volume;
  Occlusion occlusion = Occlusion::facing;
  Filter filter;
  Channels channels;
  //! The tip is moved to the closest point of the mesh to the sensor before painting.
  bool glue = false;
  //! Never null in a valid brush.
  std::shared_ptr<const ColorSource> source = std::make_shared<SolidColor>(Rgba8{255, 0, 0, 255});
};

//! Throws InvalidInput naming the value when the shape, the filter, the source or the channels are unusable.
void validate_brush(const Brush& brush);

}  // namespace scanpaint::paint
