#include "paint/undo.h"

#include <algorithm>
#include <string>
#include <utility>

#include "core/errors.h"
#include "core/memory.h"

namespace scanpaint::paint {
namespace {

void require(bool condition, const std::string& message) {
  if (!condition) throw InvalidInput("undo delta: " + message);
}

void require_indices(const std::vector<std::uint32_t>& indices, std::size_t limit, const char* what) {
  for (const std::uint32_t i : indices)
    require(i < limit,
            std::string(what) + " index " + std::to_string(i) + " out of range (" + std::to_string(limit) + ")");
}

// Moves mesh_array[keep..] into tail, or appends tail to mesh_array, as the counts say.
template <class T>
void exchange_tail(std::vector<T>& mesh_array, std::vector<T>& tail, std::size_t keep, bool truncate) {
  if (truncate) {
    tail.assign(std::make_move_iterator(mesh_array.begin() + static_cast<std::ptrdiff_t>(keep)),
                std::make_move_iterator(mesh_array.end()));
    mesh_array.resize(keep);
  } else {
    mesh_array.insert(mesh_array.end(), tail.begin(), tail.end());
    tail.clear();
    tail.shrink_to_fit();
  }
}

}  // namespace

MeshDelta MeshDelta::for_mesh(const Mesh& mesh) {
  MeshDelta delta;
  delta.vertex_count = mesh.vertex_count();
  delta.face_count = mesh.face_count();
  delta.uv_count = mesh.uvs.size();
  return delta;
}

bool MeshDelta::is_noop(const Mesh& mesh) const {
  return color_vertices.empty() && material_vertices.empty() && geometry_vertices.empty() && triangle_faces.empty() &&
         !changes_counts(mesh);
}

std::size_t MeshDelta::memory_bytes() const {
  return sizeof(MeshDelta) + capacity_bytes(color_vertices) + capacity_bytes(colors) + capacity_bytes(material_vertices) +
         capacity_bytes(materials) + capacity_bytes(geometry_vertices) + capacity_bytes(positions) + capacity_bytes(normals) +
         capacity_bytes(triangle_faces) + capacity_bytes(triangles) + capacity_bytes(tail.positions) + capacity_bytes(tail.normals) +
         capacity_bytes(tail.colors) + capacity_bytes(tail.materials) + capacity_bytes(tail.triangles) +
         capacity_bytes(uv_triangles) + capacity_bytes(tail.uvs) + capacity_bytes(tail.uv_triangles) +
         capacity_bytes(tail.face_textures);
}

void validate_delta(const Mesh& mesh, const MeshDelta& delta) {
  const std::size_t vertices = mesh.vertex_count(), faces = mesh.face_count();
  const std::size_t common_vertices = std::min(vertices, delta.vertex_count);
  const std::size_t common_faces = std::min(faces, delta.face_count);

  // Check everything first, so that a bad delta leaves mesh and delta as they were.
  require(delta.colors.size() == delta.color_vertices.size(), "colour entries disagree in size");
  require(delta.materials.size() == delta.material_vertices.size(), "material entries disagree in size");
  require(delta.positions.size() == delta.geometry_vertices.size(), "position entries disagree in size");
  require(delta.normals.empty() || delta.normals.size() == delta.geometry_vertices.size(),
          "normal entries disagree in size");
  require(delta.triangles.size() == delta.triangle_faces.size(), "triangle entries disagree in size");
  require(delta.uv_triangles.empty() || delta.uv_triangles.size() == delta.triangle_faces.size(),
          "texture coordinate entries disagree in size");
  require(delta.uv_triangles.empty() || mesh.has_uvs(), "the mesh has no texture coordinates");
  require(delta.color_vertices.empty() || mesh.colors.size() == vertices, "the mesh has no colours");
  require(delta.material_vertices.empty() || mesh.materials.size() == vertices, "the mesh has no materials");
  require(delta.normals.empty() || mesh.normals.size() == vertices, "the mesh has no normals");
  require_indices(delta.color_vertices, common_vertices, "colour vertex");
  require_indices(delta.material_vertices, common_vertices, "material vertex");
  require_indices(delta.geometry_vertices, common_vertices, "moved vertex");
  require_indices(delta.triangle_faces, common_faces, "triangle");
  if (delta.vertex_count > vertices) {
    const std::size_t added = delta.vertex_count - vertices;
    require(delta.tail.positions.size() == added, "appended positions missing");
    require(delta.tail.normals.size() == (mesh.has_normals() ? added : 0), "appended normals do not match the mesh");
    require(delta.tail.colors.size() == (mesh.has_colors() ? added : 0), "appended colours do not match the mesh");
    // Lighting coefficients may have appeared since the tail was cut (a brush that paints them): a tail
    // without them gets the defaults the other vertices got then (swap_delta).
    require(delta.tail.materials.size() == (mesh.has_materials() ? added : 0) || delta.tail.materials.empty(),
            "appended materials do not match the mesh");
  } else {
    require(delta.tail.positions.empty() && delta.tail.normals.empty() && delta.tail.colors.empty() &&
                delta.tail.materials.empty(),
            "appended vertices kept for a delta that does not append");
  }
  if (delta.face_count > faces) {
    const std::size_t added = delta.face_count - faces;
    require(delta.tail.triangles.size() == added, "appended triangles missing");
    // Per-face arrays: the tail has them exactly when the mesh has them (or has no face at all yet).
    require(delta.tail.uv_triangles.empty() ? !mesh.has_uvs()
                                            : delta.tail.uv_triangles.size() == added && mesh.uv_triangles.size() == faces,
            "appended texture coordinates by corner do not match the mesh");
    require(delta.tail.face_textures.empty()
                ? mesh.face_textures.empty()
                : delta.tail.face_textures.size() == added && mesh.face_textures.size() == faces,
            "appended face textures do not match the mesh");
  } else {
    require(delta.tail.triangles.empty() && delta.tail.uv_triangles.empty() && delta.tail.face_textures.empty(),
            "appended triangles kept for a delta that does not append");
  }
  if (delta.uv_count > mesh.uvs.size())
    require(delta.tail.uvs.size() == delta.uv_count - mesh.uvs.size(), "appended texture coordinates missing");
  else
    require(delta.tail.uvs.empty(), "appended texture coordinates kept for a delta that does not append them");
  for (const Triangle& t : delta.uv_triangles)
    for (const std::uint32_t i : t)
      require(i < delta.uv_count, "a restored face names a missing texture coordinate");
  for (const Triangle& t : delta.tail.uv_triangles)
    for (const std::uint32_t i : t)
      require(i < delta.uv_count, "an appended face names a missing texture coordinate");
  for (const std::uint16_t t : delta.tail.face_textures)
    require(t < mesh.textures.size(), "an appended face names a missing texture");
  for (const Vec2f& uv : delta.tail.uvs) require(uv.allFinite(), "an appended texture coordinate is not finite");
  const std::size_t resulting_vertices = delta.vertex_count;
  for (const Triangle& t : delta.triangles)
    for (const std::uint32_t i : t) require(i < resulting_vertices, "a restored triangle names a missing vertex");
  for (const Triangle& t : delta.tail.triangles)
    for (const std::uint32_t i : t) require(i < resulting_vertices, "an appended triangle names a missing vertex");
}

void swap_delta(Mesh& mesh, MeshDelta& delta) {
  validate_delta(mesh, delta);
  const std::size_t vertices = mesh.vertex_count(), faces = mesh.face_count();
  const bool truncate_vertices = delta.vertex_count < vertices;
  const bool truncate_faces = delta.face_count < faces;
  for (std::size_t i = 0; i < delta.color_vertices.size(); ++i)
    std::swap(mesh.colors[delta.color_vertices[i]], delta.colors[i]);
  for (std::size_t i = 0; i < delta.material_vertices.size(); ++i)
    std::swap(mesh.materials[delta.material_vertices[i]], delta.materials[i]);
  for (std::size_t i = 0; i < delta.geometry_vertices.size(); ++i) {
    std::swap(mesh.positions[delta.geometry_vertices[i]], delta.positions[i]);
    if (!delta.normals.empty()) std::swap(mesh.normals[delta.geometry_vertices[i]], delta.normals[i]);
  }
  for (std::size_t i = 0; i < delta.triangle_faces.size(); ++i) {
    std::swap(mesh.triangles[delta.triangle_faces[i]], delta.triangles[i]);
    if (!delta.uv_triangles.empty()) std::swap(mesh.uv_triangles[delta.triangle_faces[i]], delta.uv_triangles[i]);
  }

  if (delta.vertex_count != vertices) {
    const bool had_normals = mesh.has_normals(), had_colors = mesh.has_colors(), had_materials = mesh.has_materials();
    if (!truncate_vertices && had_materials && delta.tail.materials.empty())
      delta.tail.materials.assign(delta.vertex_count - vertices, kDefaultMaterial);
    exchange_tail(mesh.positions, delta.tail.positions, delta.vertex_count, truncate_vertices);
    if (had_normals) exchange_tail(mesh.normals, delta.tail.normals, delta.vertex_count, truncate_vertices);
    if (had_colors) exchange_tail(mesh.colors, delta.tail.colors, delta.vertex_count, truncate_vertices);
    if (had_materials) exchange_tail(mesh.materials, delta.tail.materials, delta.vertex_count, truncate_vertices);
  }
  if (delta.face_count != faces) {
    const bool had_uv_faces = mesh.has_uvs() || !delta.tail.uv_triangles.empty();
    const bool had_face_textures = !mesh.face_textures.empty() || !delta.tail.face_textures.empty();
    exchange_tail(mesh.triangles, delta.tail.triangles, delta.face_count, truncate_faces);
    if (had_uv_faces) exchange_tail(mesh.uv_triangles, delta.tail.uv_triangles, delta.face_count, truncate_faces);
    if (had_face_textures)
      exchange_tail(mesh.face_textures, delta.tail.face_textures, delta.face_count, truncate_faces);
  }
  const std::size_t uvs = mesh.uvs.size();
  if (delta.uv_count != uvs) exchange_tail(mesh.uvs, delta.tail.uvs, delta.uv_count, delta.uv_count < uvs);
  delta.vertex_count = vertices;
  delta.face_count = faces;
  delta.uv_count = uvs;
}

void UndoHistory::push(MeshDelta step) {
  for (const MeshDelta& d : redo_) bytes_ -= d.memory_bytes();
  redo_.clear();
  bytes_ += step.memory_bytes();
  undo_.push_back(std::move(step));
  enforce_budget(/*keep_undo_back=*/false, /*keep_redo_back=*/false);
}

const MeshDelta* UndoHistory::undo(Mesh& mesh) {
  if (undo_.empty()) return nullptr;
  MeshDelta& step = undo_.back();
  const std::size_t before = step.memory_bytes();
  swap_delta(mesh, step);
  bytes_ = bytes_ - before + step.memory_bytes();
  redo_.push_back(std::move(step));
  undo_.pop_back();
  enforce_budget(/*keep_undo_back=*/false, /*keep_redo_back=*/true);
  return &redo_.back();
}

const MeshDelta* UndoHistory::redo(Mesh& mesh) {
  if (redo_.empty()) return nullptr;
  MeshDelta& step = redo_.back();
  const std::size_t before = step.memory_bytes();
  swap_delta(mesh, step);
  bytes_ = bytes_ - before + step.memory_bytes();
  undo_.push_back(std::move(step));
  redo_.pop_back();
  enforce_budget(/*keep_undo_back=*/true, /*keep_redo_back=*/false);
  return &undo_.back();
}

void UndoHistory::record_undone(MeshDelta step) {
  if (!undo_.empty()) {
    bytes_ -= undo_.back().memory_bytes();
    undo_.pop_back();
  }
  bytes_ += step.memory_bytes();
  redo_.push_back(std::move(step));
  enforce_budget(/*keep_undo_back=*/false, /*keep_redo_back=*/false);
}

void UndoHistory::record_redone(MeshDelta step) {
  if (!redo_.empty()) {
    bytes_ -= redo_.back().memory_bytes();
    redo_.pop_back();
  }
  bytes_ += step.memory_bytes();
  undo_.push_back(std::move(step));
  enforce_budget(/*keep_undo_back=*/false, /*keep_redo_back=*/false);
}

void UndoHistory::clear() {
  undo_.clear();
  redo_.clear();
  bytes_ = 0;
}

void UndoHistory::enforce_budget(bool keep_undo_back, bool keep_redo_back) {
  // Oldest undo steps go first, then the redo steps farthest from the present. The keep flags spare the step
  // just undone or redone (the caller reports its changes), which a tail exchange may have grown.
  const std::size_t keep_undo = keep_undo_back ? 1 : 0;
  const std::size_t keep_redo = keep_redo_back ? 1 : 0;
  while (bytes_ > budget_bytes_ && undo_.size() > keep_undo) {
    bytes_ -= undo_.front().memory_bytes();
    undo_.pop_front();
    ++dropped_;
  }
  while (bytes_ > budget_bytes_ && redo_.size() > keep_redo) {
    bytes_ -= redo_.front().memory_bytes();
    redo_.erase(redo_.begin());
    ++dropped_;
  }
}

}  // namespace scanpaint::paint
