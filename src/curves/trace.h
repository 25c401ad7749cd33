#pragma once
// Tracing: a stroke of stylus tip points (mesh coordinates, as the live path gives them) becomes chains of
// mesh vertices joined edge to edge along the path the stylus traced over the surface (the paper's §6: "an
// algorithm that chains together mesh vertices lying along the path traced out by the stylus").
//
// Each sample is taken to its closest point on the surface and from there to the nearest corner of that
// triangle. Successive vertices are joined by a shortest edge path that keeps to a corridor around the
// segment between the two samples' surface points, so the chain follows the stroke instead of cutting
// across (on a sphere, an unrestricted shortest path between far samples could take the other side). When
// the corridor holds no path (a coarse mesh, a sharp fold between samples) it is widened, twice, then
// dropped. A sample farther than max_distance from the surface ends the chain; the next one on the surface
// starts a new chain. Small loops (the stylus wobbling back over its own path) are cut out as they form.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/mesh.h"
#include "core/topology.h"
#include "spatial/surface_query.h"

namespace scanpaint::curves {

struct TraceOptions {
  //! A sample farther than this from the surface (mesh units) ends the chain. Must be positive.
  float max_distance = 0;
  //! Paths between successive samples keep to vertices within this distance (mesh units) of the segment
  //! between their surface points. 0: twice the mesh's mean edge length.
  float corridor = 0;
  //! Loops of the chain shorter than this (mesh units) are cut out. 0: four times the corridor. A closed
  //! stroke (its end back at its start) is longer and stays.
  float min_loop = 0;
};

struct TracedChain {
  //! Vertex indices, each sharing an edge with the next; at least two.
  std::vector<std::uint32_t> vertices;
  //! The stroke's samples this chain was traced from: [first_sample, last_sample].
  std::size_t first_sample = 0, last_sample = 0;
};

//! Mean length of the mesh's edges (each edge once); 0 for a mesh without edges.
double mean_edge_length(const Mesh& mesh, const Topology& topology);

//! Traces one stroke. `query` is a SurfaceQuery of `mesh`. Chains of a single vertex (a stroke that never
//! left one vertex) are dropped. Throws InvalidInput for a non-finite sample or a max_distance that is not
//! positive and finite.
std::vector<TracedChain> trace_stroke(const Mesh& mesh, const Topology& topology, const spatial::SurfaceQuery& query,
                                      std::span<const Vec3f> samples, const TraceOptions& options);

//! Where a chain turns sharply: the indices of the vertices at which the chord `window` (mesh units of arc
//! length) back and the chord `window` ahead meet at more than min_angle (radians), each the sharpest turn
//! within `window` either side, in increasing order. The window spans several edges so that the zigzag of a
//! chain along mesh edges does not count. A closed chain (first vertex = last) is taken round its start;
//! otherwise vertices nearer than `window` to an end are never corners.
std::vector<std::size_t> chain_corners(const Mesh& mesh, const std::vector<std::uint32_t>& chain, double window,
                                       double min_angle);

}  // namespace scanpaint::curves
