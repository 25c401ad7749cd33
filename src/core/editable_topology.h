#pragma once
// Topology that follows local edits (the displacement brush's splits, undo of them) without a rebuild: the
// CSR adjacency of the mesh as it was built, and per changed or appended vertex an overriding row of its own.
// Rows keep the CSR's order (faces and neighbours increasing), so a row reads the same as in a topology
// rebuilt from scratch. Cost per edit: the rows of the vertices of the changed faces.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/topology.h"

namespace scanpaint {

class EditableTopology {
 public:
  EditableTopology() = default;
  //! Starts from `base`, the topology of a mesh of base.vertex_faces.rows() vertices.
  explicit EditableTopology(Topology base);

  std::size_t vertex_count() const { return slot_.size(); }
  //! The faces using v, increasing.
  std::span<const std::uint32_t> faces(std::uint32_t v) const;
  //! The vertices sharing an edge with v, increasing.
  std::span<const std::uint32_t> neighbours(std::uint32_t v) const;

  struct FaceChange {
    std::uint32_t face;
    //! The face's triangle before the change; nullopt for a face appended by it.
    std::optional<Triangle> before;
  };
  //! `mesh` holds the triangles after the changes; faces at or beyond mesh.face_count() were removed and
  //! vertices beyond mesh.vertex_count() dropped (their rows go), vertices beyond vertex_count() appended.
  //! Every face whose triangle changed, appeared or disappeared must be listed once.
  void apply(const Mesh& mesh, std::span<const FaceChange> changes);

  //! Vertices whose rows are no longer the base CSR's.
  std::size_t overridden_rows() const { return rows_.size() - free_.size(); }
  std::size_t memory_bytes() const;

 private:
  struct Row {
    std::vector<std::uint32_t> faces, neighbours;
  };
  static constexpr std::uint32_t kBase = ~std::uint32_t{0};
  Row& own(std::uint32_t v);
  void touch(std::uint32_t v);

  Topology base_;
  std::vector<std::uint32_t> slot_;  // per vertex: kBase, or its row in rows_
  std::vector<Row> rows_;
  std::vector<std::uint32_t> free_;  // rows_ entries no vertex uses
  std::vector<std::uint32_t> touched_;
  std::vector<std::uint8_t> touched_flag_;
};

}  // namespace scanpaint
