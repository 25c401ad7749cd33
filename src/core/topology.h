#pragma once
// Mesh connectivity as compressed sparse rows: vertex→face and vertex→vertex adjacency, each built in
// O(V + F), plus the checks a scanned mesh needs (components, boundary and non-manifold edges, degenerate
// and duplicate faces). Messy scans are reported, never rejected.

#include <cstdint>
#include <span>
#include <vector>

#include "core/mesh.h"

namespace scanpaint {

//! Compressed sparse rows: the entries of row r are indices[offsets[r] .. offsets[r+1]).
class Csr {
 public:
  Csr() = default;
  Csr(std::vector<std::uint32_t> offsets, std::vector<std::uint32_t> indices);

  std::size_t rows() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
  std::span<const std::uint32_t> row(std::size_t r) const {
    return {indices_.data() + offsets_[r], indices_.data() + offsets_[r + 1]};
  }
  std::size_t row_size(std::size_t r) const { return offsets_[r + 1] - offsets_[r]; }
  const std::vector<std::uint32_t>& offsets() const { return offsets_; }
  const std::vector<std::uint32_t>& indices() const { return indices_; }
  std::size_t memory_bytes() const;

 private:
  std::vector<std::uint32_t> offsets_;
  std::vector<std::uint32_t> indices_;
};

//! Row v lists the faces that use vertex v, in increasing face order. A face that names v twice (a
//! degenerate face) appears once.
Csr build_vertex_faces(const Mesh& mesh);

//! Row v lists the distinct vertices that share an edge with v, in increasing order (v itself excluded).
Csr build_vertex_vertices(const Mesh& mesh, const Csr& vertex_faces);

struct Topology {
  Csr vertex_faces;
  Csr vertex_vertices;
  std::size_t memory_bytes() const { return vertex_faces.memory_bytes() + vertex_vertices.memory_bytes(); }
};

//! Both adjacencies, built in parallel.
Topology build_topology(const Mesh& mesh);

//! Label per vertex: the connected component it belongs to (components are joined by faces), numbered
//! 0.. in order of their lowest vertex. Unreferenced vertices are components of their own.
struct Components {
  std::vector<std::uint32_t> label;
  std::uint32_t count = 0;
  //! Components that contain at least one face (isolated vertices excluded).
  std::uint32_t count_with_faces = 0;
};
Components connected_components(const Mesh& mesh, const Topology& topology);

struct TopologyReport {
  std::size_t vertices = 0;
  std::size_t faces = 0;
  std::size_t unreferenced_vertices = 0;
  std::size_t edges = 0;
  //! Edges used by exactly one face.
  std::size_t boundary_edges = 0;
  //! Edges used by three or more faces.
  std::size_t nonmanifold_edges = 0;
  //! Faces that repeat a vertex or have zero area.
  std::size_t degenerate_faces = 0;
  //! Faces with the same three vertices as an earlier face (in any order).
  std::size_t duplicate_faces = 0;
  std::uint32_t components = 0;
  std::uint32_t components_with_faces = 0;
};

TopologyReport analyze_topology(const Mesh& mesh, const Topology& topology);

}  // namespace scanpaint
