#include "core/editable_topology.h"

#include <algorithm>

#include "core/errors.h"

namespace scanpaint {

EditableTopology::EditableTopology(Topology base)
    : base_(std::move(base)), slot_(base_.vertex_faces.rows(), kBase), touched_flag_(slot_.size(), 0) {}

std::span<const std::uint32_t> EditableTopology::faces(std::uint32_t v) const {
  const std::uint32_t s = slot_[v];
  if (s == kBase) return base_.vertex_faces.row(v);
  return rows_[s].faces;
}

std::span<const std::uint32_t> EditableTopology::neighbours(std::uint32_t v) const {
  const std::uint32_t s = slot_[v];
  if (s == kBase) return base_.vertex_vertices.row(v);
  return rows_[s].neighbours;
}

EditableTopology::Row& EditableTopology::own(std::uint32_t v) {
  if (slot_[v] != kBase) return rows_[slot_[v]];
  std::uint32_t s;
  if (!free_.empty()) {
    s = free_.back();
    free_.pop_back();
  } else {
    s = static_cast<std::uint32_t>(rows_.size());
    rows_.emplace_back();
  }
  Row& row = rows_[s];
  row.faces.clear();
  row.neighbours.clear();
  if (v < base_.vertex_faces.rows()) {
    const auto f = base_.vertex_faces.row(v);
    const auto n = base_.vertex_vertices.row(v);
    row.faces.assign(f.begin(), f.end());
    row.neighbours.assign(n.begin(), n.end());
  }
  slot_[v] = s;
  return row;
}

void EditableTopology::touch(std::uint32_t v) {
  if (touched_flag_[v]) return;
  touched_flag_[v] = 1;
  touched_.push_back(v);
}

void EditableTopology::apply(const Mesh& mesh, std::span<const FaceChange> changes) {
  const std::size_t vertices = mesh.vertex_count(), faces = mesh.face_count();
  // Dropped vertices give their rows back; appended ones start empty and overridden (beyond the base CSR).
  for (std::size_t v = vertices; v < slot_.size(); ++v)
    if (slot_[v] != kBase) free_.push_back(slot_[v]);
  const std::size_t old = slot_.size();
  slot_.resize(vertices, kBase);
  touched_flag_.resize(vertices, 0);
  for (std::size_t v = old; v < vertices; ++v) {
    // Vertices that were dropped and are back (redo) may lie within the base CSR: their rows start empty too.
    const auto u = static_cast<std::uint32_t>(v);
    Row& row = own(u);
    row.faces.clear();
    row.neighbours.clear();
  }
  const auto distinct = [](const Triangle& t, std::uint32_t out[3]) {
    int n = 0;
    out[n++] = t[0];
    if (t[1] != t[0]) out[n++] = t[1];
    if (t[2] != t[0] && t[2] != t[1]) out[n++] = t[2];
    return n;
  };
  std::uint32_t vs[3];
  for (const FaceChange& c : changes) {
    if (c.before) {
      const int n = distinct(*c.before, vs);
      for (int k = 0; k < n; ++k) {
        if (vs[k] >= vertices) continue;
        std::vector<std::uint32_t>& row = own(vs[k]).faces;
        const auto it = std::lower_bound(row.begin(), row.end(), c.face);
        if (it != row.end() && *it == c.face) row.erase(it);
        touch(vs[k]);
      }
    }
  }
  for (const FaceChange& c : changes) {
    if (c.face >= faces) continue;
    const int n = distinct(mesh.triangles[c.face], vs);
    for (int k = 0; k < n; ++k) {
      SCANPAINT_CHECK(vs[k] < vertices, "EditableTopology: a triangle names a missing vertex");
      std::vector<std::uint32_t>& row = own(vs[k]).faces;
      const auto it = std::lower_bound(row.begin(), row.end(), c.face);
      if (it == row.end() || *it != c.face) row.insert(it, c.face);
      touch(vs[k]);
    }
  }
  for (const std::uint32_t v : touched_) {
    touched_flag_[v] = 0;
    Row& row = own(v);
    row.neighbours.clear();
    for (const std::uint32_t f : row.faces)
      for (const std::uint32_t w : mesh.triangles[f])
        if (w != v) row.neighbours.push_back(w);
    std::sort(row.neighbours.begin(), row.neighbours.end());
    row.neighbours.erase(std::unique(row.neighbours.begin(), row.neighbours.end()), row.neighbours.end());
  }
  touched_.clear();
}

std::size_t EditableTopology::memory_bytes() const {
  std::size_t bytes = base_.memory_bytes() + slot_.capacity() * 4 + free_.capacity() * 4 + touched_.capacity() * 4 +
                      touched_flag_.capacity() + rows_.capacity() * sizeof(Row);
  for (const Row& r : rows_) bytes += (r.faces.capacity() + r.neighbours.capacity()) * 4;
  return bytes;
}

}  // namespace scanpaint
