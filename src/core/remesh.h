#pragma once
// Local remeshing on the editable topology: edge splitting (midpoint bisection, longest edge first) and
// refinement of the triangles around a set of vertices. The mesh and its EditableTopology are edited in
// place and kept in step; what changed comes back in an EdgeSplitRecord so that a caller holding other
// indices (the canvas: undo, voxel hash, ray index) can follow. Vertices and faces are only appended or
// rewritten, never removed or renumbered: every vertex keeps its index, new vertices come after the old.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <utility>
#include <vector>

#include "core/editable_topology.h"
#include "core/mesh.h"

namespace scanpaint {

struct EdgeSplitOptions {
  //! Edges longer than this (in mesh units) are split; must be > 0.
  float max_edge_length = 0.0f;
  //! At most this many splits per call; what is left over stays long (a later call can go on).
  std::size_t max_splits = std::size_t{1} << 14;
  //! The new vertex's normal: the normalized sum of the edge's ends' (true), or zero (false, for a caller
  //! that recomputes normals after).
  bool interpolate_normals = true;
};

//! What a split pass changed, for callers that index the mesh: counts before, faces rewritten or appended.
struct EdgeSplitRecord {
  std::size_t splits = 0;
  //! Every face a split rewrote (with its triangle before that split) or appended (before = nullopt), in
  //! the order of the splits; a face split several times appears once per split, the first entry holding
  //! its triangle from before the call. New vertices are [vertices_before, mesh.vertex_count()).
  std::vector<EditableTopology::FaceChange> faces;
  //! When the mesh has texture coordinates by corner: parallel to `faces`, each rewritten face's UV triangle
  //! before that split ({0, 0, 0} for an appended face), so that undo can restore Mesh::uv_triangles.
  std::vector<Triangle> uv_before;
  std::size_t vertices_before = 0, faces_before = 0;
  void clear() {
    splits = 0;
    faces.clear();
    uv_before.clear();
    vertices_before = faces_before = 0;
  }
};

//! Reusable buffers of the split passes (a caller splitting every sample keeps one to avoid allocations).
struct EdgeSplitScratch {
  struct Entry {
    float length_squared;
    std::uint32_t a, b;
    //! Longest first; ties by index so the order never depends on the heap's history.
    bool operator<(const Entry& o) const {
      if (length_squared != o.length_squared) return length_squared < o.length_squared;
      if (a != o.a) return a > o.a;
      return b > o.b;
    }
  };
  std::vector<Entry> heap;
  std::vector<std::uint32_t> edge_faces;
  std::vector<EditableTopology::FaceChange> changes;
};

//! Whether an edge made by a split (new vertex, neighbour) may be split further; empty: every edge may.
using EdgeEligible = std::function<bool(std::uint32_t, std::uint32_t)>;

//! Splits edge (a, b) at its midpoint: appends one vertex (position, normal as options say, colour and
//! material rounded means of the ends' when the mesh has them) and, for each face on the edge, rewrites it
//! in place and appends the other half, both keeping the face's orientation; `topology` follows. Returns
//! the new vertex. A face naming a and b without the edge between them is left alone. Appends to `record`.
//! Texture coordinates (Mesh::uvs by corner) follow: each face's new corner gets the mean of its UVs at a
//! and b, a new UV per distinct pair (one per side of a UV seam); the appended half keeps the face's
//! texture (face_textures). New UVs are appended after the others; `record.uv_before` gets each changed
//! face's UV triangle from before the split (what the canvas's undo restores).
//! Precondition: a != b, both < mesh.vertex_count(), topology is mesh's.
std::uint32_t split_edge(Mesh& mesh, EditableTopology& topology, std::uint32_t a, std::uint32_t b,
                         bool interpolate_normal, EdgeSplitRecord& record, EdgeSplitScratch& scratch);

//! Splits, longest first, every edge among `seeds` longer than options.max_edge_length, then the edges
//! the splits make that `eligible` accepts and that are still too long, until none is left or
//! options.max_splits were made. Longest-edge bisection: an edge waits while a face on it has a longer edge
//! (by more than a hair) above the bound, which is split first; so angles stay bounded below. Edges made
//! that `eligible` refuses may stay long. Seeds may repeat and may name edges that no longer exist.
//! `record` is cleared, then filled. Returns the number of splits.
std::size_t split_long_edges(Mesh& mesh, EditableTopology& topology,
                             std::span<const std::pair<std::uint32_t, std::uint32_t>> seeds,
                             const EdgeSplitOptions& options, const EdgeEligible& eligible,
                             EdgeSplitRecord& record, EdgeSplitScratch& scratch);

//! The region forms of split_long_edges: seeds are the edges from each of `vertices` to its neighbours
//! (split_edges_at: the edges a moved vertex stretched), or every edge of every face around each of
//! `vertices` (refine_around: refinement of a region). Same ordering, record and result.
std::size_t split_edges_at(Mesh& mesh, EditableTopology& topology, std::span<const std::uint32_t> vertices,
                           const EdgeSplitOptions& options, const EdgeEligible& eligible, EdgeSplitRecord& record,
                           EdgeSplitScratch& scratch);
std::size_t refine_around(Mesh& mesh, EditableTopology& topology, std::span<const std::uint32_t> vertices,
                          const EdgeSplitOptions& options, const EdgeEligible& eligible, EdgeSplitRecord& record,
                          EdgeSplitScratch& scratch);

}  // namespace scanpaint
