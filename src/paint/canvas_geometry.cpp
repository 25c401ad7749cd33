// The canvas's geometry edits: the displacement brush (move, split the edges it stretched, recompute normals)
// and refinement under the brush, with the index (topology, voxel hash, ray index) following each edit.

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/editable_topology.h"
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
// An edge defers to a longer edge of a triangle it borders unless that one is within this factor (squared):
// longest-edge bisection, which keeps angles bounded below instead of cutting slivers.
constexpr float kLongerFactor = 1.0001f;

std::uint8_t mean_byte(std::uint8_t a, std::uint8_t b) {
  return static_cast<std::uint8_t>((static_cast<unsigned>(a) + b + 1u) / 2u);
}

}  // namespace

SurfaceQuery& Canvas::surface() {
  ensure_surface_query();
  if (surface_->needs_commit()) surface_->commit();
  return *surface_;
}

const SurfaceQuery* Canvas::ray_index() { return surface_ ? &surface() : nullptr; }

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

void Canvas::remember_face(std::uint32_t f) {
  if (f >= stroke_face_count_) return;
  const std::uint32_t slot = face_slot_[f];
  if (slot < stroke_faces_.size() && stroke_faces_[slot].face == f) return;
  face_slot_[f] = static_cast<std::uint32_t>(stroke_faces_.size());
  stroke_faces_.push_back({f, mesh_.triangles[f]});
}

void Canvas::push_edge(std::uint32_t a, std::uint32_t b, float limit_squared) {
  const float length_squared = (mesh_.positions[a] - mesh_.positions[b]).squaredNorm();
  if (!(length_squared > limit_squared)) return;
  edge_heap_.push_back({length_squared, std::min(a, b), std::max(a, b)});
  std::push_heap(edge_heap_.begin(), edge_heap_.end());
}

std::uint32_t Canvas::split_edge(std::uint32_t a, std::uint32_t b, bool interpolate_normal) {
  edge_faces_.clear();
  const auto fa = topology_->faces(a), fb = topology_->faces(b);
  std::set_intersection(fa.begin(), fa.end(), fb.begin(), fb.end(), std::back_inserter(edge_faces_));
  const auto m = static_cast<std::uint32_t>(mesh_.vertex_count());
  const Vec3f position = 0.5f * (mesh_.positions[a] + mesh_.positions[b]);
  mesh_.positions.push_back(position);
  Vec3f normal = Vec3f::Zero();
  if (interpolate_normal) {
    normal = mesh_.normals[a] + mesh_.normals[b];
    const float length = normal.norm();
    normal = length > 0.0f ? Vec3f(normal / length) : Vec3f::Zero();
  }
  mesh_.normals.push_back(normal);
  const Rgba8 ca = mesh_.colors[a], cb = mesh_.colors[b];
  mesh_.colors.push_back({mean_byte(ca.r, cb.r), mean_byte(ca.g, cb.g), mean_byte(ca.b, cb.b), mean_byte(ca.a, cb.a)});
  if (mesh_.has_materials()) {
    const Material ma = mesh_.materials[a], mb = mesh_.materials[b];
    mesh_.materials.push_back({mean_byte(ma.specular, mb.specular), mean_byte(ma.shininess, mb.shininess)});
  }
  voxels_->add_vertex(m);
  std::vector<EditableTopology::FaceChange> changes;
  changes.reserve(2 * edge_faces_.size());
  for (const std::uint32_t f : edge_faces_) {
    const Triangle t = mesh_.triangles[f];
    int k = 0;
    while (k < 3 && !((t[k] == a && t[(k + 1) % 3] == b) || (t[k] == b && t[(k + 1) % 3] == a))) ++k;
    if (k == 3) continue;  // a degenerate face naming a and b without the edge between them
    remember_face(f);
    // (x, y, c) becomes (x, m, c) in place and (m, y, c) appended: both keep the face's orientation.
    Triangle first = t, second = t;
    first[(k + 1) % 3] = m;
    second[k] = m;
    const auto g = static_cast<std::uint32_t>(mesh_.face_count());
    mesh_.triangles[f] = first;
    mesh_.triangles.push_back(second);
    changes.push_back({f, t});
    changes.push_back({g, std::nullopt});
    edit_faces_.push_back(f);
    edit_faces_.push_back(g);
  }
  grow_scratch();
  topology_->apply(mesh_, changes);
  return m;
}

template <class Eligible>
std::size_t Canvas::split_long_edges(float limit, std::size_t cap, bool interpolate_normal, Eligible&& eligible) {
  const float limit_squared = limit * limit;
  const std::vector<Vec3f>& positions = mesh_.positions;
  std::size_t splits = 0;
  while (!edge_heap_.empty() && splits < cap) {
    std::pop_heap(edge_heap_.begin(), edge_heap_.end());
    const EdgeEntry e = edge_heap_.back();
    edge_heap_.pop_back();
    const auto row = topology_->neighbours(e.a);
    if (!std::binary_search(row.begin(), row.end(), e.b)) continue;  // split already
    // Longest-edge bisection: a triangle on this edge with a longer edge has that one split first.
    bool deferred = false;
    edge_faces_.clear();
    const auto fa = topology_->faces(e.a), fb = topology_->faces(e.b);
    std::set_intersection(fa.begin(), fa.end(), fb.begin(), fb.end(), std::back_inserter(edge_faces_));
    for (const std::uint32_t f : edge_faces_) {
      const Triangle& t = mesh_.triangles[f];
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t x = t[k], y = t[(k + 1) % 3];
        const float l2 = (positions[x] - positions[y]).squaredNorm();
        if (l2 > e.length_squared * kLongerFactor && l2 > limit_squared) {
          push_edge(x, y, limit_squared);
          deferred = true;
        }
      }
    }
    if (deferred) {
      edge_heap_.push_back(e);
      std::push_heap(edge_heap_.begin(), edge_heap_.end());
      continue;
    }
    const std::uint32_t m = split_edge(e.a, e.b, interpolate_normal);
    ++splits;
    for (const std::uint32_t w : topology_->neighbours(m))
      if (eligible(m, w)) push_edge(m, w, limit_squared);
  }
  edge_heap_.clear();
  stats_.splits += splits;
  return splits;
}

bool Canvas::refine_under_brush() {
  const float detail = brush_.source->detail_length();
  const float limit = std::max(0.5f * detail, kRefineFloorEdges * mean_edge_length_);
  const float limit_squared = limit * limit;
  edit_faces_.clear();
  moved_.clear();
  edge_heap_.clear();
  const std::vector<Vec3f>& positions = mesh_.positions;
  // The triangles around the vertices in the volume; only edges touching the volume are split further.
  for (const InsideVertex& c : inside_)
    for (const std::uint32_t f : topology_->faces(c.vertex)) {
      const Triangle& t = mesh_.triangles[f];
      for (int k = 0; k < 3; ++k) push_edge(t[k], t[(k + 1) % 3], limit_squared);
    }
  const auto eligible = [&](std::uint32_t a, std::uint32_t b) {
    BrushSweep::Hit hit;
    return sweep_.contains(positions[a], hit) || sweep_.contains(positions[b], hit) ||
           sweep_.contains(0.5f * (positions[a] + positions[b]), hit);
  };
  if (split_long_edges(limit, kMaxRefineSplitsPerSample, /*interpolate_normal=*/true, eligible) == 0) return false;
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
  edge_heap_.clear();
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
  const float limit_squared = d.max_edge_length * d.max_edge_length;
  for (const std::uint32_t v : moved_)
    for (const std::uint32_t w : topology_->neighbours(v)) push_edge(v, w, limit_squared);
  split_long_edges(d.max_edge_length, kMaxDisplaceSplitsPerSample, /*interpolate_normal=*/false,
                   [](std::uint32_t, std::uint32_t) { return true; });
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
