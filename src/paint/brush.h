#pragma once
// A brush: its volume, how paint finds the vertices in it (fill), which of them it may reach (occlusion),
// what paint it lays down (colour source, channels) and how (filter), and whether its tip is glued to the
// surface (paper §4.4).

#include <memory>
#include <optional>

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

//! The displacement brush (paper §4.3, the bumpy wolf): each sample moves the vertices it reaches along the
//! brush direction instead of painting them, and splits the edges that stretches too long (the
//! re-polygonalization the paper wished for).
struct Displacement {
  //! How far a vertex moves per sample, mesh units, > 0: amount · the filter's alpha at its distance from the
  //! tip (so `over` moves every reached vertex by amount, `distance` tapers it to nothing at the edge).
  float amount = 0;
  //! +1 pulls the surface towards the stylus (against the brush direction), -1 pushes it in.
  int sign = 1;
  //! Edges longer than this after a sample are split (longest first, with the triangles on both sides, so
  //! no T-junction appears), mesh units, > 0.
  float max_edge_length = 0;
};

//! Brush dynamics: the tip force of the pose (a pressure-sensitive stylus, an analog trigger) shapes the brush
//! per sample. response = force^gamma (0..1); each range present is then min + response · (max - min).
//! Applied only to poses that carry a force reading (BrushPose::force >= 0); others paint the brush as set.
struct PressureRange {
  float min = 1.0f;
  float max = 1.0f;
  float at(float response) const { return min + response * (max - min); }
};
struct Pressure {
  //! Factors of the brush's size (every dimension of its shape; a cone's angle stays), each in (0, 16].
  //! Applied in steps of 1/64 so that the brush volume is rebuilt only when the size really changes.
  std::optional<PressureRange> radius;
  //! The filter's alpha, each in [0, 1].
  std::optional<PressureRange> alpha;
  //! > 0: 1 linear, < 1 soft (light touches count more), > 1 firm.
  float gamma = 1.0f;
  //! force clamped to [0, 1], then raised to gamma.
  float response(float force) const;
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
  //! When set the brush moves the surface and paints nothing (source, channels unused).
  std::optional<Displacement> displace;
  //! Before painting, split the triangles under the brush until their edges are at most half the source's
  //! detail_length() (nothing happens for sources without detail), so the paint shows it.
  bool refine = false;
  //! Tip force shapes the size and alpha per sample (see Pressure).
  std::optional<Pressure> pressure;
};

//! Throws InvalidInput naming the value when the shape, the filter, the source, the channels or the
//! displacement are unusable.
void validate_brush(const Brush& brush);

}  // namespace scanpaint::paint
