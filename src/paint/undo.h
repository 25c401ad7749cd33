#pragma once
// Undo and redo per stroke, stored as sparse deltas: the previous values of the vertices a stroke touched,
// nothing else. Applying a delta exchanges its values with the mesh's, so the same call undoes a step and,
// applied again, redoes it. Geometry has room in the same delta: moved vertices (positions with their
// normals), rewritten triangles with their texture coordinates (Mesh::uv_triangles), and vertices, triangles
// and texture coordinates appended at the end of the arrays (what edge splits add, core/remesh).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::paint {

struct MeshDelta {
  std::vector<std::uint32_t> color_vertices;
  std::vector<Rgba8> colors;
  std::vector<std::uint32_t> material_vertices;
  std::vector<Material> materials;
  //! Moved vertices: their positions and, when the mesh has normals, their normals (one per entry).
  std::vector<std::uint32_t> geometry_vertices;
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<std::uint32_t> triangle_faces;
  std::vector<Triangle> triangles;
  //! Empty, or the UV triangles of triangle_faces (one per entry) for a mesh with texture coordinates.
  std::vector<Triangle> uv_triangles;
  //! The vertex and face counts on the other side of the delta. When they are below the mesh's, applying
  //! the delta truncates the mesh and keeps the cut-off tail here; when above, it appends the kept tail.
  std::size_t vertex_count = 0;
  std::size_t face_count = 0;
  //! The same for the texture coordinates (Mesh::uvs), which splits only append and their undo cuts off.
  std::size_t uv_count = 0;
  struct Tail {
    std::vector<Vec3f> positions, normals;
    std::vector<Rgba8> colors;
    std::vector<Material> materials;
    std::vector<Triangle> triangles;
    std::vector<Vec2f> uvs;
    //! Of the appended faces, when the mesh has texture coordinates by corner / a texture index per face.
    std::vector<Triangle> uv_triangles;
    std::vector<std::uint16_t> face_textures;
  } tail;

  //! A delta that changes no count of `mesh` (the starting point for recording values).
  static MeshDelta for_mesh(const Mesh& mesh);
  bool changes_counts(const Mesh& mesh) const {
    return vertex_count != mesh.vertex_count() || face_count != mesh.face_count() || uv_count != mesh.uvs.size();
  }
  //! True when applying the delta to `mesh` would change nothing.
  bool is_noop(const Mesh& mesh) const;
  //! Bytes held (capacities), for the undo budget.
  std::size_t memory_bytes() const;
};

//! Throws InvalidInput, naming the problem, when swap_delta(mesh, delta) would be refused.
void validate_delta(const Mesh& mesh, const MeshDelta& delta);

//! Exchanges the delta's values with the mesh's (sparse entries, then the tail). A tail cut before the mesh
//! had lighting coefficients appends its vertices with the default coefficients (what every vertex got when
//! they appeared). Throws InvalidInput, leaving
//! both untouched, when an entry's index is out of range of the smaller side or the arrays disagree in size.
void swap_delta(Mesh& mesh, MeshDelta& delta);

//! The undo and redo stacks of a canvas, bounded by a memory budget.
class UndoHistory {
 public:
  explicit UndoHistory(std::size_t budget_bytes) : budget_bytes_(budget_bytes) {}

  //! Records a step (the previous values of what it changed) and clears the redo stack. Drops the oldest
  //! steps until the history fits the budget; a step larger than the whole budget is not kept at all.
  void push(MeshDelta step);
  bool can_undo() const { return !undo_.empty(); }
  bool can_redo() const { return !redo_.empty(); }
  //! Applies the newest step to mesh and moves it to the redo stack; returns it (now holding the values it
  //! replaced), or nullptr when there is nothing to undo. Throws as swap_delta. The returned step is kept
  //! even if exchanging a geometry tail grew it past the budget (the next push trims it).
  const MeshDelta* undo(Mesh& mesh);
  //! The reverse of undo().
  const MeshDelta* redo(Mesh& mesh);
  void clear();

  // Rebuilding a history from a record of what happened (journal recovery, session/journal.h), for an undo
  // or redo whose change has already been applied to the mesh: `step` holds the values it replaced.
  //! What undo() does to the stacks: the newest undo step is dropped, `step` becomes the newest redo step.
  void record_undone(MeshDelta step);
  //! What redo() does to the stacks: the newest redo step is dropped, `step` becomes the newest undo step and
  //! the rest of the redo stack stays.
  void record_redone(MeshDelta step);
  //! The newest undo / redo step, or nullptr.
  const MeshDelta* newest_undo() const { return undo_.empty() ? nullptr : &undo_.back(); }
  const MeshDelta* newest_redo() const { return redo_.empty() ? nullptr : &redo_.back(); }

  std::size_t undo_depth() const { return undo_.size(); }
  std::size_t redo_depth() const { return redo_.size(); }
  std::size_t memory_bytes() const { return bytes_; }
  std::size_t budget_bytes() const { return budget_bytes_; }
  //! Steps dropped so far to stay within the budget.
  std::size_t dropped() const { return dropped_; }

 private:
  void enforce_budget(bool keep_undo_back, bool keep_redo_back);

  std::size_t budget_bytes_;
  std::deque<MeshDelta> undo_;   // oldest first
  std::vector<MeshDelta> redo_;  // most recently undone last
  std::size_t bytes_ = 0;
  std::size_t dropped_ = 0;
};

}  // namespace scanpaint::paint
