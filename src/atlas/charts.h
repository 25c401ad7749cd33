#pragma once
// Chart segmentation for UV atlases: the faces of a mesh grouped into planar-ish charts bounded by creases,
// each a topological disc, and the topology checks on a chart that the flattening relies on.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::atlas {

//! Across edge k of face f (from corner k to corner k + 1): the face on the other side, or -1 when the edge
//! is a boundary, non-manifold (three or more faces), joins two faces of opposite orientation, or belongs to
//! a face of zero area. opposite_edge gives the neighbour's edge index.
struct FaceAdjacency {
  std::vector<std::array<std::int32_t, 3>> neighbour;
  std::vector<std::array<std::uint8_t, 3>> opposite_edge;
};
FaceAdjacency build_face_adjacency(const Mesh& mesh);

struct SegmentOptions {
  //! A chart grows while each new face's normal is within this angle of the chart's mean normal.
  double max_cone_deg = 60.0;
  //! Charts grow only across edges whose two faces' normals differ by less than this: they end at creases.
  double max_crease_deg = 60.0;
};

//! Grows charts from seeds (flattest faces first), each one face at a time from its cheapest neighbour
//! (the least normal deviation), refusing a face that would close a hole or pinch the chart, so that charts
//! come out as discs. Every face is in exactly one chart; a face of zero area is a chart of its own. Returns
//! the chart index of each face.
std::vector<std::uint32_t> segment_charts(const Mesh& mesh, const FaceAdjacency& adjacency,
                                          const SegmentOptions& options = {});

//! A chart as its own small mesh: corners joined across the chart's inner edges share a local vertex, so a
//! mesh vertex where the chart meets itself only at a point becomes two local vertices.
struct ChartMesh {
  std::vector<std::uint32_t> faces;          //!< mesh faces, sorted
  std::vector<Triangle> triangles;           //!< per face, local vertex indices
  std::vector<std::uint32_t> local_to_mesh;  //!< local vertex -> mesh vertex
  std::size_t inner_edges = 0;
  std::size_t boundary_edges = 0;
  std::size_t boundary_loops = 0;
  //! False when the chart's boundary is not a set of simple loops (it cannot be a disc).
  bool manifold_boundary = true;
  long euler_characteristic() const {
    return static_cast<long>(local_to_mesh.size()) - static_cast<long>(inner_edges + boundary_edges) +
           static_cast<long>(faces.size());
  }
  //! Euler characteristic 1 and one boundary loop.
  bool is_disc() const { return manifold_boundary && euler_characteristic() == 1 && boundary_loops == 1; }
};
//! The chart of the given faces (any order; sorted in the result).
ChartMesh build_chart_mesh(const Mesh& mesh, const FaceAdjacency& adjacency, std::vector<std::uint32_t> faces);

//! Splits a chart in two: the faces nearer (in steps across the chart's inner edges) to one of two faces far
//! apart than to the other. Both halves are connected and non-empty; needs at least two faces.
std::array<std::vector<std::uint32_t>, 2> split_chart(const FaceAdjacency& adjacency,
                                                      std::span<const std::uint32_t> sorted_faces);

}  // namespace scanpaint::atlas
