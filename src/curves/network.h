#pragma once
// A curve network on a mesh: curves are chains of mesh vertices, each sharing an edge with the next. A new
// curve's ends snap to the network (to a curve's end, to a curve it crosses just before its end, or to the
// nearest vertex of a curve) within a snap radius, so strokes drawn by hand meet. The graph view splits the
// curves where they meet or cross: its nodes are the vertices where curves end, cross, branch or join, and
// its arcs are the chains of curve edges between nodes. Curves made of mesh edges can only cross at a shared
// vertex (edges of a triangle mesh meet only at vertices), so every crossing is found exactly.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/mesh.h"
#include "core/topology.h"

namespace scanpaint::curves {

class EdgePathFinder;

struct Curve {
  //! Each vertex shares a mesh edge with the next; at least two vertices.
  std::vector<std::uint32_t> vertices;
  //! The curve comes back to its first vertex.
  bool closed() const { return vertices.size() > 2 && vertices.front() == vertices.back(); }
};

//! What one end of a new curve was snapped to.
enum class SnapTarget {
  none,          //!< nothing within the snap radius: the end stays where it was traced
  curve_end,     //!< an end of an existing open curve
  crossing,      //!< a vertex of a curve the stroke crossed just before its end (the overshoot is cut)
  curve_vertex,  //!< the nearest vertex of an existing curve
  own_start,     //!< the curve's own start: the curve is closed
};
const char* to_string(SnapTarget target);

struct EndSnap {
  SnapTarget target = SnapTarget::none;
  std::uint32_t vertex = 0;  //!< the end vertex after snapping
};

struct AddedCurve {
  std::size_t index = 0;  //!< in CurveNetwork::curves()
  EndSnap start, end;
};

//! The undirected key of the mesh edge {a, b}.
inline std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t{a} << 32) | b;
}

struct NetworkArc {
  std::uint32_t from = 0, to = 0;       //!< node indices (equal for a loop with one node)
  std::vector<std::uint32_t> vertices;  //!< from's vertex .. to's vertex
};

struct NetworkGraph {
  //! Mesh vertex of each node, in increasing order.
  std::vector<std::uint32_t> nodes;
  std::vector<NetworkArc> arcs;
  //! Node index of a mesh vertex, for the vertices that are nodes.
  std::unordered_map<std::uint32_t, std::uint32_t> node_of_vertex;
  //! Arc index of each curve edge (edge_key).
  std::unordered_map<std::uint64_t, std::uint32_t> arc_of_edge;
};

class CurveNetwork {
 public:
  explicit CurveNetwork(std::size_t vertex_count = 0) : uses_(vertex_count, 0) {}

  std::size_t vertex_count() const { return uses_.size(); }
  const std::vector<Curve>& curves() const { return curves_; }
  bool empty() const { return curves_.empty(); }
  //! True when some curve passes through vertex v.
  bool on_curve(std::uint32_t v) const { return v < uses_.size() && uses_[v] > 0; }

  //! Snaps the chain's ends to the network within snap_radius (mesh units, straight-line distance; 0: no
  //! snapping) and adds it. An end goes, in this order of preference, to the nearest end of an open curve,
  //! to the last vertex of another curve the chain passed through within snap_radius of its end (cutting the
  //! overshoot), or to the nearest vertex of a curve; a gap is bridged by a shortest edge path. The end of a
  //! curve whose start did not snap closes the curve when it comes within snap_radius of that start (and the
  //! curve is longer than three snap radii). Nothing is added, and nullopt returned, when snapping leaves a
  //! single vertex (a short stroke whose two ends snapped to the same point). Throws InvalidInput for a chain
  //! of fewer than two vertices, a vertex out of range, successive vertices that share no edge, or a negative
  //! or non-finite radius.
  std::optional<AddedCurve> add_curve(std::vector<std::uint32_t> chain, const Mesh& mesh, const Csr& vertex_vertices,
                       float snap_radius);
  //! Adds the chain as it is (a curve read from a file). Throws as add_curve.
  std::size_t add_curve_exact(std::vector<std::uint32_t> chain, const Csr& vertex_vertices);
  //! Removes the most recently added curve (undo of the last stroke); false when there is none.
  bool remove_last();

  //! Every curve edge once (edge_key).
  std::vector<std::uint64_t> edges() const;
  //! Nodes and arcs (see the top of this file). Nodes: vertices where the number of curve edges is not two,
  //! and the ends of open curves; a loop with no such vertex gets one node at its lowest vertex.
  NetworkGraph graph() const;

 private:
  void check_chain(const std::vector<std::uint32_t>& chain, const Csr& vertex_vertices) const;
  EndSnap snap_end(std::vector<std::uint32_t>& chain, const Mesh& mesh, EdgePathFinder& finder, double radius,
                   bool may_close) const;
  void insert(std::vector<std::uint32_t> chain);

  std::vector<Curve> curves_;
  std::vector<std::uint32_t> uses_;  // per mesh vertex: how many curve vertices sit on it
};

//! The chains of a network after the mesh's topology changed (displacement refinement split edges, or the
//! undo of such splits took the new vertices away), so that they run along mesh edges again: vertices the
//! mesh no longer has (index past its vertex count) are dropped, and two successive vertices that no longer
//! share an edge are joined by a shortest edge path no longer than max_bridge (a split edge: through its
//! new midpoint); where there is none the chain is cut in two. Pieces of fewer than two vertices are
//! dropped. Chains that still run along edges come back unchanged. Throws InvalidInput for a topology of
//! another vertex count or a negative max_bridge.
std::vector<std::vector<std::uint32_t>> rethread_chains(const std::vector<std::vector<std::uint32_t>>& chains,
                                                        const Mesh& mesh, const Csr& vertex_vertices,
                                                        double max_bridge);

}  // namespace scanpaint::curves
