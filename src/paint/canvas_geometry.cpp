// The canvas's geometry edits: the displacement brush (move, split the edges it stretched, recompute normals)
// and refinement under the brush. The splitting itself is core/remesh's; here the canvas's own indices
// (undo of the stroke, voxel hash, ray index, scratch) follow what it changed.

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/editable_topology.h"
#include "core/remesh.h"
#include "core/voxel_hash.h"
#include "paint/canvas.h"
#include "spatial/surface_query.h"

namespace scanpaint::paint {
namespace {

// Splits per sample are capped so that one sample cannot stall the stroke (or exhaust memory); what is left
// over is split by the next samples that reach it.
constexpr std::size_t kMaxDisplaceSplitsPerSample = std::size_t{1} << 14;
constexpr std::size_t kMaxRefineSplitsPerSample = std::size_t{1} << 15;
// Refinement never splits edges shorter than this many mean edge lengths, whatever the source's detail.
constexpr float kRefineFloorEdges = 1.0f / 32.0f;

}  // namespace

spatial::SurfaceQuery& Canvas::surface() {
  ensure_surface_query();
  if (surface_->needs_commit()) surface_->commit();
  return *surface_;
}

const spatial::SurfaceQuery* Canvas::ray_index() { return surface_ ? &surface() : nullptr; }

void Canvas::grow_scratch() {
  const std::size_t vertices = mesh_.vertex_count(), faces = mesh_.face_count();
  if (vertex_stamp_.size() < vertices) {
    vertex_stamp_.resize(vertices, 0);
    inside_slot_.resize(vertices, kOutside);
    stroke_slot_.resize(vertices, 0);
    geometry_slot_.resize(vertices, 0);
  }
  if (face_stamp_.size() < faces) {
    face_stamp_.resize(faces, 0);
    face_slot_.resize(faces, 0);
  }
}

void Canvas::remember_geometry(std::uint32_t v) {
  if (v >= stroke_vertex_count_) return;  // appended by the stroke: undone as a whole
  const std::uint32_t slot = geometry_slot_[v];
  if (slot < stroke_geometry_.size() && stroke_geometry_[slot].vertex == v) return;
  geometry_slot_[v] = static_cast<std::uint32_t>(stroke_geometry_.size());
  stroke_geometry_.push_back({v, mesh_.positions[v], mesh_.normals[v]});
}

void Canvas::remember_face(std::uint32_t f, const Triangle& before, const Triangle& uv_before) {
  if (f >= stroke_face_count_) return;
  const std::uint32_t slot = face_slot_[f];
  if (slot < stroke_faces_.size() && stroke_faces_[slot].face == f) return;
  face_slot_[f] = static_cast<std::uint32_t>(stroke_faces_.size());
  stroke_faces_.push_back({f, before, uv_before});
}

void Canvas::absorb_splits() {
  // Texture coordinates by corner come with their UV triangles before each split (core/remesh).
  const bool uvs = split_record_.uv_before.size() == split_record_.faces.size();
  for (std::size_t i = 0; i < split_record_.faces.size(); ++i) {
    const EditableTopology::FaceChange& c = split_record_.faces[i];
    if (c.before) remember_face(c.face, *c.before, uvs ? split_record_.uv_before[i] : Triangle{0, 0, 0});
    edit_faces_.push_back(c.face);
  }
  for (std::size_t v = split_record_.vertices_before; v < mesh_.vertex_count(); ++v)
    voxels_->add_vertex(static_cast<std::uint32_t>(v));
  grow_scratch();
  stats_.splits += split_record_.splits;
}

bool Canvas::refine_under_brush() {
  const float detail = brush_.source->detail_length();
  const EdgeSplitOptions options{.max_edge_length = std::max(0.5f * detail, kRefineFloorEdges * mean_edge_length_),
                                 .max_splits = kMaxRefineSplitsPerSample,
                                 .interpolate_normals = true};
  edit_faces_.clear();
  moved_.clear();
  const std::vector<Vec3f>& positions = mesh_.positions;
  // The triangles around the vertices in the volume; only edges touching the volume are split further.
  region_vertices_.clear();
  for (const InsideVertex& c : inside_) region_vertices_.push_back(c.vertex);
  const EdgeEligible eligible = [&](std::uint32_t a, std::uint32_t b) {
    BrushSweep::Hit hit;
    return sweep_.contains(positions[a], hit) || sweep_.contains(positions[b], hit) ||
           sweep_.contains(0.5f * (positions[a] + positions[b]), hit);
  };
  refine_around(mesh_, *topology_, region_vertices_, options, eligible, split_record_, split_scratch_);
  absorb_splits();
  if (split_record_.splits == 0) return false;
  finish_geometry_sample(/*recompute_normals=*/false);
  return true;
}

void Canvas::weigh_displacement() {
  const float reach = volume_->reach();
  pending_.clear();
  for (const std::uint32_t slot : selected_) {
    const float alpha = filter_alpha(sample_filter_, inside_[slot].tip_distance, reach);
    if (alpha > 0.0f) pending_.push_back({slot, alpha, Rgba8{}});
  }
}

void Canvas::displace() {
  const Displacement& d = *brush_.displace;
  moved_.clear();
  edit_faces_.clear();
  // Pull moves against the brush direction (towards the stylus), push along it; each vertex follows the
  // direction of the pose that governs it in the sweep.
  const float scale = -static_cast<float>(d.sign) * d.amount;
  for (const PendingPaint& p : pending_) {
    const InsideVertex& c = inside_[p.slot];
    const std::uint32_t v = c.vertex;
    remember_geometry(v);
    const Vec3f old = mesh_.positions[v];
    mesh_.positions[v] = old + (scale * p.alpha) * sweep_.direction_at(c.s);
    voxels_->move_vertex(v, old);
    moved_.push_back(v);
  }
  stats_.moved = moved_.size();
  const EdgeSplitOptions options{.max_edge_length = d.max_edge_length,
                                 .max_splits = kMaxDisplaceSplitsPerSample,
                                 .interpolate_normals = false};
  split_edges_at(mesh_, *topology_, moved_, options, /*eligible=*/{}, split_record_, split_scratch_);
  absorb_splits();
  finish_geometry_sample(/*recompute_normals=*/true);
  changes_.vertices = normal_vertices_;
  changes_.geometry = !changes_.vertices.empty();
  stats_.painted = moved_.size();
  stats_.changed = changes_.vertices.size();
}

void Canvas::finish_geometry_sample(bool recompute_normals) {
  const std::uint32_t generation = next_generation();
  normal_vertices_.clear();
  const auto add = [&](std::uint32_t v) {
    if (vertex_stamp_[v] == generation) return;
    vertex_stamp_[v] = generation;
    normal_vertices_.push_back(v);
  };
  // Moved vertices and their ring (their face normals changed), and every vertex of a split face (new
  // vertices, and old ones whose fan changed).
  for (const std::uint32_t v : moved_) {
    add(v);
    for (const std::uint32_t w : topology_->neighbours(v)) add(w);
  }
  for (const std::uint32_t f : edit_faces_)
    for (const std::uint32_t v : mesh_.triangles[f]) add(v);
  if (recompute_normals) {
    for (const std::uint32_t v : normal_vertices_) {
      remember_geometry(v);
      Vec3f n = Vec3f::Zero();
      for (const std::uint32_t f : topology_->faces(v)) n += face_normal_weighted(mesh_, mesh_.triangles[f]);
      const float length = n.norm();
      mesh_.normals[v] = length > 0.0f ? Vec3f(n / length) : Vec3f::Zero();
    }
  }
  note_edges_of(normal_vertices_);
  // The local occlusion index of the stroke, when it holds faces, catches up at its next use.
  const bool local = !local_box_.empty();
  if (!surface_ && !local) return;
  // The ray index: every face whose corner moved, and every face rewritten or appended.
  ray_faces_.clear();
  for (const std::uint32_t v : moved_)
    for (const std::uint32_t f : topology_->faces(v)) ray_faces_.push_back(f);
  ray_faces_.insert(ray_faces_.end(), edit_faces_.begin(), edit_faces_.end());
  if (local) local_edits_.insert(local_edits_.end(), ray_faces_.begin(), ray_faces_.end());
  if (surface_) surface_->update_faces(ray_faces_);
}

}  // namespace scanpaint::paint
