#include "paint/canvas.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "core/editable_topology.h"
#include "core/errors.h"
#include "core/memory.h"
#include "core/topology.h"
#include "core/voxel_hash.h"
#include "spatial/surface_query.h"
#include "spatial/triangle_distance.h"

namespace scanpaint::paint {
namespace {

// Voxels a third of the brush reach: a sphere's box spans about 7³ voxels, which balances hash look-ups of
// empty voxels against candidates outside the brush. The hash is rebuilt only when the ideal size leaves
// [1/2, 2] times the current one, so small brush changes cost nothing.
constexpr float kVoxelsPerReach = 3.0f;
// Occlusion rays ignore hits this close (in mean edge lengths) to either end, so a vertex does not shadow
// itself through its own triangle fan and a glued tip does not through the triangle it sits on.
constexpr float kOcclusionEpsilonEdges = 0.25f;
// Below this many rays the occlusion test runs on the calling thread.
constexpr std::size_t kParallelRays = 128;
// Rays against the local occlusion index choose its blocks once per run of this many.
constexpr std::size_t kRayRun = 32;

bool needs_surface_query(const Brush& brush) { return brush.glue || brush.occlusion == Occlusion::visible; }

}  // namespace

void validate_brush(const Brush& brush) {
  (void)make_brush_volume(brush.shape);
  validate_filter(brush.filter);
  if (!brush.source) throw InvalidInput("brush has no colour source");
  if (!brush.channels.any()) throw InvalidInput("brush paints no channel (colour, specular or shininess)");
  if (const auto& d = brush.displace) {
    if (!(d->amount > 0.0f) || !std::isfinite(d->amount))
      throw InvalidInput("displacement amount must be positive and finite, got " + std::to_string(d->amount));
    if (d->sign != 1 && d->sign != -1)
      throw InvalidInput("displacement sign must be +1 (pull) or -1 (push), got " + std::to_string(d->sign));
    if (!(d->max_edge_length > 0.0f) || !std::isfinite(d->max_edge_length))
      throw InvalidInput("displacement max_edge_length must be positive and finite, got " +
                         std::to_string(d->max_edge_length));
  }
  if (const auto& p = brush.pressure) {
    if (!(p->gamma > 0.0f && p->gamma <= 100.0f))
      throw InvalidInput("pressure gamma must be in (0, 100], got " + std::to_string(p->gamma));
    if (const auto& r = p->radius) {
      for (const float f : {r->min, r->max})
        if (!(f > 0.0f && f <= 16.0f))
          throw InvalidInput("pressure radius factors must be in (0, 16], got " + std::to_string(f));
      (void)make_brush_volume(scaled_shape(brush.shape, std::min(r->min, r->max)));
      (void)make_brush_volume(scaled_shape(brush.shape, std::max(r->min, r->max)));
    }
    if (const auto& a = p->alpha) {
      for (const float f : {a->min, a->max})
        if (!(f >= 0.0f && f <= 1.0f)) throw InvalidInput("pressure alpha must be in [0, 1], got " + std::to_string(f));
    }
  }
}

float Pressure::response(float force) const { return std::pow(std::clamp(force, 0.0f, 1.0f), gamma); }

Canvas::Canvas(Mesh& mesh, const Brush& brush, const CanvasOptions& options)
    : mesh_(mesh), options_(options), history_(options.undo_budget_bytes) {
  validate_brush(brush);
  if (mesh_.vertex_count() >= kOutside) throw InvalidInput("mesh has too many vertices for 32-bit indices");
  brush_ = brush;
  volume_ = make_brush_volume(brush_.shape);
  sample_filter_ = brush_.filter;
  rebuild_index();
  if (brush_.channels.materials()) mesh_.ensure_materials();
}

Canvas::~Canvas() = default;

void Canvas::rebuild_index() {
  mesh_.validate();
  mesh_.ensure_colors();
  if (!mesh_.has_normals()) compute_vertex_normals(mesh_);
  report(options_.progress, "paint index: topology", 0.0);
  topology_ = std::make_unique<EditableTopology>(build_topology(mesh_));
  base_voxel_size_ = VoxelHash::suggest_voxel_size(mesh_);
  // suggest_voxel_size is about 2.5 mean edges; the occlusion epsilon is measured in edges.
  mean_edge_length_ = base_voxel_size_ / 2.5f;
  longest_edge_ = 0;
  for (const Triangle& t : mesh_.triangles)
    for (int k = 0; k < 3; ++k)
      longest_edge_ = std::max(longest_edge_, (mesh_.positions[t[k]] - mesh_.positions[t[(k + 1) % 3]]).norm());
  const std::size_t vertices = mesh_.vertex_count(), faces = mesh_.face_count();
  vertex_stamp_.assign(vertices, 0);
  inside_slot_.assign(vertices, kOutside);
  stroke_slot_.assign(vertices, 0);
  face_stamp_.assign(faces, 0);
  geometry_slot_.assign(vertices, 0);
  face_slot_.assign(faces, 0);
  generation_ = 0;
  reset_local_occlusion();
  report(options_.progress, "paint index: voxel hash", 0.4);
  voxels_.reset();
  ensure_voxel_hash();
  if (surface_ || needs_surface_query(brush_)) {
    report(options_.progress, "paint index: ray index", 0.7);
    surface_.reset();
    ensure_surface_query();
  }
  report(options_.progress, "paint index", 1.0);
}

void Canvas::ensure_voxel_hash() {
  const float ideal = std::max(base_voxel_size_, volume_->reach() / kVoxelsPerReach);
  if (voxels_) {
    const float ratio = ideal / voxels_->voxel_size();
    if (ratio >= 0.5f && ratio <= 2.0f) return;
  }
  voxels_ = std::make_unique<VoxelHash>(mesh_.positions, ideal);
}

void Canvas::ensure_surface_query() {
  if (!surface_) surface_ = std::make_unique<spatial::SurfaceQuery>(mesh_);
}

float Canvas::voxel_size() const { return voxels_->voxel_size(); }

std::size_t Canvas::memory_bytes() const {
  return topology_->memory_bytes() + voxels_->memory_bytes() + capacity_bytes(vertex_stamp_) + capacity_bytes(inside_slot_) +
         capacity_bytes(face_stamp_) + capacity_bytes(stroke_slot_) + capacity_bytes(inside_) + capacity_bytes(selected_) + capacity_bytes(reached_) +
         capacity_bytes(queue_) + capacity_bytes(pending_) + capacity_bytes(blocked_) + capacity_bytes(stroke_) + capacity_bytes(changes_.vertices) +
         capacity_bytes(changes_.triangles) + capacity_bytes(geometry_slot_) + capacity_bytes(face_slot_) + capacity_bytes(stroke_geometry_) +
         capacity_bytes(stroke_faces_);
}

void Canvas::set_brush(const Brush& brush) {
  validate_brush(brush);
  std::unique_ptr<BrushVolume> volume = make_brush_volume(brush.shape);
  end_stroke();
  brush_ = brush;
  volume_ = std::move(volume);
  size_factor_ = 1.0f;
  sample_filter_ = brush_.filter;
  ensure_voxel_hash();
  if (needs_surface_query(brush_)) ensure_surface_query();
  if (brush_.channels.materials()) mesh_.ensure_materials();
}

void Canvas::begin_stroke() {
  end_stroke();
  reset_local_occlusion();
  in_stroke_ = true;
  stroke_vertex_count_ = mesh_.vertex_count();
  stroke_face_count_ = mesh_.face_count();
  stroke_uv_count_ = mesh_.uvs.size();
}

void Canvas::end_stroke() {
  if (!in_stroke_) return;
  in_stroke_ = false;
  reset_local_occlusion();
  last_pose_.reset();
  // The undo step holds the stroke's starting values of the vertices that really changed; vertices and faces
  // the stroke appended go as a whole (the delta's counts are those at the start of the stroke).
  std::size_t color_count = 0, material_count = 0;
  std::erase_if(stroke_, [&](const StrokeVertex& r) { return r.vertex >= stroke_vertex_count_; });
  for (const StrokeVertex& r : stroke_) {
    if (mesh_.colors[r.vertex] != r.start_color) ++color_count;
    if (!mesh_.materials.empty() && mesh_.materials[r.vertex] != r.start_material) ++material_count;
  }
  MeshDelta delta = MeshDelta::for_mesh(mesh_);
  delta.vertex_count = stroke_vertex_count_;
  delta.face_count = stroke_face_count_;
  delta.uv_count = stroke_uv_count_;
  const auto same = [](const Vec3f& x, const Vec3f& y) { return std::memcmp(x.data(), y.data(), sizeof(Vec3f)) == 0; };
  for (const StrokeGeometry& g : stroke_geometry_) {
    if (same(mesh_.positions[g.vertex], g.position) && same(mesh_.normals[g.vertex], g.normal)) continue;
    delta.geometry_vertices.push_back(g.vertex);
    delta.positions.push_back(g.position);
    delta.normals.push_back(g.normal);
  }
  const bool uvs = mesh_.has_uvs();
  for (const StrokeFace& r : stroke_faces_) {
    if (mesh_.triangles[r.face] == r.triangle && (!uvs || mesh_.uv_triangles[r.face] == r.uv_triangle)) continue;
    delta.triangle_faces.push_back(r.face);
    delta.triangles.push_back(r.triangle);
    if (uvs) delta.uv_triangles.push_back(r.uv_triangle);
  }
  stroke_geometry_.clear();
  stroke_faces_.clear();
  delta.color_vertices.reserve(color_count);
  delta.colors.reserve(color_count);
  delta.material_vertices.reserve(material_count);
  delta.materials.reserve(material_count);
  for (const StrokeVertex& r : stroke_) {
    if (mesh_.colors[r.vertex] != r.start_color) {
      delta.color_vertices.push_back(r.vertex);
      delta.colors.push_back(r.start_color);
    }
    if (!mesh_.materials.empty() && mesh_.materials[r.vertex] != r.start_material) {
      delta.material_vertices.push_back(r.vertex);
      delta.materials.push_back(r.start_material);
    }
  }
  stroke_.clear();
  if (!delta.is_noop(mesh_)) history_.push(std::move(delta));
}

std::uint32_t Canvas::next_generation() {
  if (++generation_ == 0) {
    // Once every 2^32 samples: restart the stamps.
    std::fill(vertex_stamp_.begin(), vertex_stamp_.end(), 0u);
    std::fill(face_stamp_.begin(), face_stamp_.end(), 0u);
    generation_ = 1;
  }
  return generation_;
}

BrushPose Canvas::glued(const BrushPose& sensor_pose) {
  validate_pose(sensor_pose, "brush pose");
  BrushPose pose = sensor_pose;
  pose.orientation.normalize();
  if (brush_.glue) {
    // While the ray index has uncommitted face changes (a displacement stroke), committing it for every
    // sample would cost more than painting: glue_point searches near the tip then, and commits only when
    // that fails.
    pose.tip = glue_point(pose.tip);
  }
  return pose;
}

Vec3f Canvas::glue_point(const Vec3f& p) {
  if (!p.allFinite()) throw InvalidInput("glue_point: the point is not finite");
  ensure_surface_query();
  if (surface_->needs_commit())
    if (const std::optional<Vec3f> local = local_closest_point(p)) return *local;
  if (const std::optional<spatial::ClosestPoint> closest = surface().closest_point(p)) return closest->point;
  return p;
}

std::optional<Vec3f> Canvas::local_closest_point(const Vec3f& p) {
  const float edge = longest_edge_ * (1.0f + 1e-4f) + 1e-30f;
  float radius = std::max(volume_->reach(), 2.0f * edge);
  for (int round = 0; round < 3; ++round) {
    const std::uint32_t generation = next_generation();
    double best_squared = std::numeric_limits<double>::infinity();
    Vec3f best = p;
    voxels_->for_each_in_radius(p, radius, [&](std::uint32_t v) {
      for (const std::uint32_t f : topology_->faces(v)) {
        if (face_stamp_[f] == generation) continue;
        face_stamp_[f] = generation;
        const Triangle& t = mesh_.triangles[f];
        const spatial::TrianglePoint hit =
            spatial::closest_point_on_triangle(p, mesh_.positions[t[0]], mesh_.positions[t[1]], mesh_.positions[t[2]]);
        if (hit.distance_squared < best_squared) {
          best_squared = hit.distance_squared;
          best = hit.point;
        }
      }
    });
    if (std::isfinite(best_squared)) {
      // A closer face would have a corner within d + edge of p, inside what was searched.
      const float d = static_cast<float>(std::sqrt(best_squared));
      if (d + edge <= radius) return best;
      radius = (d + edge) * (1.0f + 1e-4f);
    } else {
      radius *= 4.0f;
    }
  }
  return std::nullopt;
}

void Canvas::note_edges_of(std::span<const std::uint32_t> vertices) {
  for (const std::uint32_t v : vertices) {
    if (v >= mesh_.vertex_count()) continue;
    for (const std::uint32_t w : topology_->neighbours(v))
      longest_edge_ = std::max(longest_edge_, (mesh_.positions[v] - mesh_.positions[w]).norm());
  }
}

void Canvas::apply_pressure(float force) {
  // The volume follows the size in steps of 1/64 of the brush's own (rebuilding a volume is cheap; the voxel
  // hash keeps the cell size chosen for the brush as set, which answers any radius exactly).
  float factor = 1.0f;
  sample_filter_ = brush_.filter;
  if (brush_.pressure && force >= 0.0f) {
    const float response = brush_.pressure->response(force);
    if (const auto& r = brush_.pressure->radius) factor = std::max(1.0f, std::round(r->at(response) * 64.0f)) / 64.0f;
    if (const auto& a = brush_.pressure->alpha) sample_filter_.alpha = std::clamp(a->at(response), 0.0f, 1.0f);
  }
  if (factor != size_factor_) {
    volume_ = make_brush_volume(scaled_shape(brush_.shape, factor));
    size_factor_ = factor;
  }
}

const ChangeSet& Canvas::paint(const BrushPose& sensor_pose) {
  apply_pressure(sensor_pose.force);
  const BrushPose pose = glued(sensor_pose);
  if (!in_stroke_) begin_stroke();
  const BrushPose from = last_pose_ ? *last_pose_ : pose;
  return paint_segment(from, pose);
}

const ChangeSet& Canvas::paint_segment(const BrushPose& from, const BrushPose& to) {
  sweep_.assign(*volume_, from, to);
  stats_ = SampleStats{};
  stats_.substeps = sweep_.substeps();
  changes_.clear();
  const std::size_t vertices_before = mesh_.vertex_count(), faces_before = mesh_.face_count();
  collect_inside();
  if (brush_.refine && brush_.source->detail_length() > 0.0f && refine_under_brush()) collect_inside();
  if (brush_.fill == Fill::flood) {
    flood_fill();
  } else {
    selected_.clear();
    for (std::uint32_t i = 0; i < inside_.size(); ++i)
      if (inside_[i].facing) selected_.push_back(i);
    stats_.filled = inside_.size();
  }
  if (brush_.displace) {
    weigh_displacement();
    if (brush_.occlusion == Occlusion::visible) {
      // Each displacement sample changes faces; committing the ray index for the next sample's rays would
      // cost more than the sample (an overlay BVH of every face the stroke touched). The rays test the faces
      // near the brush instead, which hold every possible blocker.
      if (options_.local_displacement_occlusion) {
        apply_local_occlusion();
      } else {
        apply_occlusion();
      }
    }
    displace();
  } else {
    weigh_paint();
    if (brush_.occlusion == Occlusion::visible) apply_occlusion();
    lay_paint();
    if (mesh_.vertex_count() != vertices_before) {
      // Refinement appended vertices: they are new geometry whether or not the paint reached them.
      const std::uint32_t generation = next_generation();
      for (const std::uint32_t v : changes_.vertices) vertex_stamp_[v] = generation;
      for (auto v = static_cast<std::uint32_t>(vertices_before); v < mesh_.vertex_count(); ++v)
        if (vertex_stamp_[v] != generation) changes_.vertices.push_back(v);
      changes_.geometry = true;
    }
  }
  changes_.topology = mesh_.vertex_count() != vertices_before || mesh_.face_count() != faces_before;
  collect_triangles(changes_, next_generation());
  last_pose_ = to;
  return changes_;
}

void Canvas::collect_inside() {
  const std::uint32_t generation = next_generation();
  inside_.clear();
  const std::vector<Vec3f>& positions = mesh_.positions;
  const std::vector<Vec3f>& normals = mesh_.normals;
  const bool test_facing = brush_.occlusion != Occlusion::none;
  const Vec3f start_direction = sweep_.from().direction();
  // Directions along the sweep stay within a chord of 2 sin(turn / 2) of the start direction, so a vertex
  // whose normal has a larger dot product with it (in size) faces the same way all along: no trigonometry.
  const float turn = sweep_.direction_turn_bound();
  const float chord = 2.0f * std::sin(0.5f * std::min(turn, 3.15f)) + 1e-5f;
  const float chord_squared = chord * chord;
  std::size_t candidates = 0;
  for (const Aabb& box : sweep_.covering_boxes()) {
    voxels_->for_each_candidate(box, [&](std::uint32_t v) {
      if (vertex_stamp_[v] == generation) return;  // already seen through an overlapping box
      vertex_stamp_[v] = generation;
      ++candidates;
      BrushSweep::Hit hit;
      if (!sweep_.contains(positions[v], hit)) {
        inside_slot_[v] = kOutside;
        return;
      }
      bool facing = true;
      if (test_facing) {
        const float start_dot = normals[v].dot(start_direction);
        if (turn == 0.0f || start_dot * start_dot > chord_squared * normals[v].squaredNorm()) {
          facing = start_dot < 0.0f;
        } else {
          facing = normals[v].dot(sweep_.direction_at(hit.s)) < 0.0f;
        }
      }
      inside_slot_[v] = static_cast<std::uint32_t>(inside_.size());
      inside_.push_back({v, hit.s, hit.tip_distance, facing});
    });
  }
  stats_.candidates = candidates;
  stats_.in_volume = inside_.size();
}

void Canvas::seed_from_ray(const BrushPose& pose) {
  // The paper's seed: the vertex closest to the ray from the tip along the brush direction; here among the
  // vertices inside the volume that the brush may paint (so a thin shell seeds on the side facing the brush).
  const Vec3f d = pose.direction();
  const std::vector<Vec3f>& positions = mesh_.positions;
  std::uint32_t best = kOutside;
  float best_off_ray = std::numeric_limits<float>::infinity(), best_along = 0;
  for (std::uint32_t i = 0; i < inside_.size(); ++i) {
    const InsideVertex& c = inside_[i];
    if (!c.facing) continue;
    const Vec3f w = positions[c.vertex] - pose.tip;
    const float along = w.dot(d);
    const float off_ray = along > 0 ? std::max(0.0f, w.squaredNorm() - along * along) : w.squaredNorm();
    // Nearest the ray, then nearest the tip along it, then the lowest index: independent of visiting order.
    const bool better =
        best == kOutside || off_ray < best_off_ray ||
        (off_ray == best_off_ray && (along < best_along || (along == best_along && c.vertex < inside_[best].vertex)));
    if (better) {
      best = i;
      best_off_ray = off_ray;
      best_along = along;
    }
  }
  if (best != kOutside && !reached_[best]) {
    reached_[best] = 1;
    queue_.push_back(best);
  }
}

void Canvas::flood_fill() {
  reached_.assign(inside_.size(), 0);
  queue_.clear();
  seed_from_ray(sweep_.to());
  if (sweep_.from().tip != sweep_.to().tip || sweep_.from().orientation.coeffs() != sweep_.to().orientation.coeffs())
    seed_from_ray(sweep_.from());
  const std::uint32_t generation = generation_;
  // Breadth-first over mesh edges, through every vertex inside the volume (facing or not: the flood
  // follows the surface, the occlusion test decides what gets paint).
  for (std::size_t head = 0; head < queue_.size(); ++head) {
    const std::uint32_t v = inside_[queue_[head]].vertex;
    for (const std::uint32_t w : topology_->neighbours(v)) {
      if (vertex_stamp_[w] != generation) continue;  // not a candidate: outside every box, so outside
      const std::uint32_t slot = inside_slot_[w];
      if (slot == kOutside || reached_[slot]) continue;
      reached_[slot] = 1;
      queue_.push_back(slot);
    }
  }
  stats_.filled = queue_.size();
  selected_.clear();
  for (const std::uint32_t slot : queue_)
    if (inside_[slot].facing) selected_.push_back(slot);
}

void Canvas::weigh_paint() {
  const std::vector<Vec3f>& positions = mesh_.positions;
  const Filter& filter = sample_filter_;
  const ColorSource& source = *brush_.source;
  const float reach = volume_->reach();
  pending_.clear();
  for (const std::uint32_t slot : selected_) {
    const InsideVertex& c = inside_[slot];
    const std::uint32_t v = c.vertex;
    float alpha = filter_alpha(filter, c.tip_distance, reach);
    // A vertex already holding this much alpha from the stroke would not change: skip it (and its ray). The
    // paint's own alpha only lowers the filter's, so the test comes before the (maybe costly) texture look-up.
    const std::uint32_t record = stroke_slot_[v];
    const bool covered = record < stroke_.size() && stroke_[record].vertex == v;
    if (covered && !(alpha > stroke_[record].alpha)) continue;
    const Rgba8 paint = source.color_at(v, positions[v]);
    if (paint.a != 255) alpha *= static_cast<float>(paint.a) / 255.0f;
    if (!(alpha > 0.0f)) continue;
    if (covered && !(alpha > stroke_[record].alpha)) continue;
    pending_.push_back({slot, alpha, paint});
  }
}

void Canvas::apply_occlusion() {
  const spatial::SurfaceQuery& query = surface();
  cast_occlusion_rays(query);
}

namespace {

// The local occlusion index holds the faces meeting a box larger than the box of a sample's segments by this
// many brush reaches ahead (along the way the tip moves), so that it serves the next samples of a stroke
// without growing,
constexpr float kLocalOcclusionMarginReaches = 1.0f;
// and by this many all round.
constexpr float kLocalOcclusionSideReaches = 0.25f;
// Past this many blocks (each a BVH the rays may visit) the index starts over around the current sample.
constexpr std::size_t kLocalOcclusionMaxBlocks = 256;
// Its blocks are cut by cubes this many brush reaches wide.
constexpr float kLocalOcclusionBlockReaches = 1.0f;

bool occlusion_boxes_meet(const Aabb& a, const Aabb& b) {
  return !((a.min.array() > b.max.array()).any() || (a.max.array() < b.min.array()).any());
}

bool occlusion_box_holds(const Aabb& box, const Vec3f& p) {
  return (p.array() >= box.min.array()).all() && (p.array() <= box.max.array()).all();
}

// Boxes covering `a` minus the inside of `b` (their union holds every point of a outside b; they may touch b).
template <class Fn>
void for_each_occlusion_box_outside(const Aabb& a, const Aabb& b, Fn&& fn) {
  if (b.empty() || !occlusion_boxes_meet(a, b)) {
    fn(a);
    return;
  }
  Aabb rest = a;
  for (int k = 0; k < 3; ++k) {
    if (rest.min[k] < b.min[k]) {
      Aabb piece = rest;
      piece.max[k] = b.min[k];
      fn(piece);
      rest.min[k] = b.min[k];
    }
    if (rest.max[k] > b.max[k]) {
      Aabb piece = rest;
      piece.min[k] = b.max[k];
      fn(piece);
      rest.max[k] = b.max[k];
    }
  }
}

}  // namespace

void Canvas::reset_local_occlusion() {
  if (local_occlusion_) local_occlusion_->clear();
  local_box_ = Aabb{};
  local_edits_.clear();
}

void Canvas::grow_local_occlusion(const Aabb& near) {
  // The new box: the segments' box with a margin. The index keeps what it holds (blocks far from the new box
  // are dropped after the catch-up); the faces to add are those meeting the new box that it does not hold.
  // By the invariant (see local_box_) a face with a corner in the old box is held or listed in local_edits_
  // (the catch-up adds those), and a face meeting the new box has a corner within the longest edge of it:
  // only vertices in that enlarged box and outside the old one need a look.
  if (local_occlusion_->block_count() >= kLocalOcclusionMaxBlocks) reset_local_occlusion();
  const Aabb old_box = local_box_;
  // The margin lies ahead, along the way the tip last moved (a thin one all round for the wobble): a stroke
  // sweeps the box forward and the index builds the faces of the area swept, so the margin sideways would
  // only add faces.
  Aabb box = near;
  const float reach = volume_->reach();
  const Vec3f step = sweep_.to().tip - sweep_.from().tip;
  const Vec3f ahead = step.squaredNorm() > 0.0f ? Vec3f(step.normalized()) : Vec3f::Zero();
  const float margin = kLocalOcclusionMarginReaches * reach, all_round = kLocalOcclusionSideReaches * reach;
  box.min -= Vec3f::Constant(all_round) + margin * (-ahead).cwiseMax(0.0f);
  box.max += Vec3f::Constant(all_round) + margin * ahead.cwiseMax(0.0f);
  Aabb scan = box;
  const float edge = longest_edge_ * (1.0f + 1e-4f) + 1e-30f;
  scan.min -= Vec3f::Constant(edge);
  scan.max += Vec3f::Constant(edge);
  const std::uint32_t vertex_generation = next_generation();
  const std::uint32_t face_generation = vertex_generation;
  local_faces_.clear();
  const std::vector<Vec3f>& positions = mesh_.positions;
  for_each_occlusion_box_outside(scan, old_box, [&](const Aabb& piece) {
    voxels_->for_each_candidate(piece, [&](std::uint32_t v) {
      if (vertex_stamp_[v] == vertex_generation) return;
      vertex_stamp_[v] = vertex_generation;
      const Vec3f& p = positions[v];
      if (!occlusion_box_holds(scan, p) || (!old_box.empty() && occlusion_box_holds(old_box, p))) return;
      for (const std::uint32_t f : topology_->faces(v)) {
        if (face_stamp_[f] == face_generation) continue;
        face_stamp_[f] = face_generation;
        if (local_occlusion_->holds(f)) continue;
        const Triangle& t = mesh_.triangles[f];
        Aabb face_box;
        for (const std::uint32_t c : t) face_box.extend(positions[c]);
        if (occlusion_boxes_meet(face_box, box)) local_faces_.push_back(f);
      }
    });
  });
  local_occlusion_->add_blocks(mesh_, local_faces_);
  local_box_ = box;
}

void Canvas::apply_local_occlusion() {
  // A segment from a governing tip to a vertex in the brush lies in the box of the tips and the vertices to
  // test; a triangle blocking it meets that box. The local index holds every face meeting a larger box
  // (local_box_), grown when a sample's box leaves it, and follows the faces each sample changes: the rays test
  // it alone, so the whole mesh's ray index needs no commit during the stroke.
  if (pending_.empty()) {
    stats_.occlusion_faces = 0;
    return;
  }
  const Vec3f a = sweep_.from().tip, b = sweep_.to().tip;
  Aabb near;
  near.extend(a);
  near.extend(b);
  for (const PendingPaint& p : pending_) near.extend(mesh_.positions[inside_[p.slot].vertex]);
  const Vec3f slack = Vec3f::Constant(1e-5f * near.diagonal() + 1e-30f);
  near.min -= slack;
  near.max += slack;
  if (!local_occlusion_) local_occlusion_ = std::make_unique<spatial::LocalOcclusionIndex>();
  local_occlusion_->set_block_size(kLocalOcclusionBlockReaches * volume_->reach());
  const bool grow =
      local_box_.empty() || !occlusion_box_holds(local_box_, near.min) || !occlusion_box_holds(local_box_, near.max);
  if (grow) grow_local_occlusion(near);
  // Catch up with the faces changed since the last sample: held ones take their new triangle, the others join
  // the fresh part when they meet the box (appended by a split; a changed face not held and outside the box
  // stays out, as a split face lies inside its parent and only vertices inside the box move).
  const std::uint32_t generation = next_generation();
  local_faces_.clear();
  local_fresh_.clear();
  const std::vector<Vec3f>& positions = mesh_.positions;
  for (const std::uint32_t f : local_edits_) {
    if (f >= mesh_.face_count() || face_stamp_[f] == generation) continue;
    face_stamp_[f] = generation;
    if (local_occlusion_->holds(f)) {
      local_faces_.push_back(f);
      continue;
    }
    Aabb face_box;
    for (const std::uint32_t c : mesh_.triangles[f]) face_box.extend(positions[c]);
    if (occlusion_boxes_meet(face_box, local_box_)) local_fresh_.push_back(f);
  }
  local_edits_.clear();
  local_occlusion_->update(mesh_, local_faces_);
  local_occlusion_->add_fresh(local_fresh_);
  if (grow) local_occlusion_->drop_outside(local_box_);
  local_occlusion_->commit(mesh_);
  local_occlusion_->focus(near);
  stats_.occlusion_faces = local_occlusion_->size();
  stats_.occlusion_built = local_occlusion_->take_built_faces();
  // One ray at a time: measured cheaper than LocalOcclusionIndex::occluded_batch's packets (BM_LocalOcclusionRays).
  cast_occlusion_rays(*local_occlusion_);
}

template <class Query>
void Canvas::cast_occlusion_rays(const Query& query) {
  const std::size_t n = pending_.size();
  blocked_.assign(n, 0);
  const float epsilon = kOcclusionEpsilonEdges * mean_edge_length_;
  const std::vector<Vec3f>& positions = mesh_.positions;
  const auto test = [&](std::size_t begin, std::size_t end) {
    if constexpr (std::is_same_v<Query, spatial::LocalOcclusionIndex>) {
      // Runs of neighbouring rays (the brush's vertices come voxel by voxel, so a run's segments fan out from
      // the tip to a small patch) choose the local index's blocks once: each ray then tests the few blocks
      // meeting its run's box instead of every block focused for the sample. The same blocks a ray could meet
      // are visited in the same order, so the answers are occluded()'s.
      std::vector<std::uint32_t> blocks(query.focused_blocks());
      for (std::size_t start = begin; start < end; start += kRayRun) {
        const std::size_t stop = std::min(end, start + kRayRun);
        Aabb box;
        for (std::size_t i = start; i < stop; ++i) {
          const InsideVertex& c = inside_[pending_[i].slot];
          box.extend(sweep_.tip_at(c.s));
          box.extend(positions[c.vertex]);
        }
        // The part of a segment a ray tests lies in the box of its ends up to rounding: a margin far above it.
        const float magnitude = box.min.cwiseAbs().cwiseMax(box.max.cwiseAbs()).maxCoeff();
        const Vec3f slack = Vec3f::Constant(1e-5f * (box.diagonal() + magnitude) + 1e-30f);
        box.min -= slack;
        box.max += slack;
        const std::span<const std::uint32_t> chosen(blocks.data(), query.select(box, blocks));
        for (std::size_t i = start; i < stop; ++i) {
          const InsideVertex& c = inside_[pending_[i].slot];
          blocked_[i] = query.occluded(sweep_.tip_at(c.s), positions[c.vertex], epsilon, chosen) ? 1 : 0;
        }
      }
    } else {
      for (std::size_t i = begin; i < end; ++i) {
        const InsideVertex& c = inside_[pending_[i].slot];
        blocked_[i] = query.occluded(sweep_.tip_at(c.s), positions[c.vertex], epsilon) ? 1 : 0;
      }
    }
  };
  if (n < kParallelRays) {
    test(0, n);
  } else {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kParallelRays / 2),
                      [&](const tbb::blocked_range<std::size_t>& r) { test(r.begin(), r.end()); });
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (!blocked_[i]) pending_[kept++] = pending_[i];
  pending_.resize(kept);
  stats_.rays = n;
}

void Canvas::lay_paint() {
  const Channels channels = brush_.channels;
  for (const PendingPaint& p : pending_) {
    const std::uint32_t v = inside_[p.slot].vertex;
    std::uint32_t record = stroke_slot_[v];
    if (record >= stroke_.size() || stroke_[record].vertex != v) {
      record = static_cast<std::uint32_t>(stroke_.size());
      stroke_slot_[v] = record;
      stroke_.push_back({v, mesh_.colors[v], mesh_.materials.empty() ? Material{} : mesh_.materials[v], 0.0f});
    }
    StrokeVertex& r = stroke_[record];
    // Per-stroke coverage: the vertex shows its value from the start of the stroke composited with the
    // largest alpha of the stroke (weigh_paint kept only samples that raise it).
    r.alpha = p.alpha;
    bool changed = false;
    if (channels.color) {
      const Rgba8 value = composite(r.start_color, p.paint, p.alpha);
      if (value != mesh_.colors[v]) {
        mesh_.colors[v] = value;
        changed = true;
      }
    }
    if (channels.materials()) {
      const std::uint8_t target = luminance(p.paint);
      Material value = mesh_.materials[v];
      if (channels.specular) value.specular = composite_byte(r.start_material.specular, target, p.alpha);
      if (channels.shininess) value.shininess = composite_byte(r.start_material.shininess, target, p.alpha);
      if (value != mesh_.materials[v]) {
        mesh_.materials[v] = value;
        changed = true;
      }
    }
    if (changed) changes_.vertices.push_back(v);
  }
  stats_.painted = pending_.size();
  stats_.changed = changes_.vertices.size();
}

void Canvas::collect_triangles(ChangeSet& changes, std::uint32_t generation) {
  for (const std::uint32_t v : changes.vertices) {
    for (const std::uint32_t f : topology_->faces(v)) {
      if (face_stamp_[f] == generation) continue;
      face_stamp_[f] = generation;
      changes.triangles.push_back(f);
    }
  }
}

bool Canvas::can_undo() const {
  if (history_.can_undo()) return true;
  // A stroke in progress is undoable once it painted, moved or split anything (a displacement stroke keeps no
  // colour records, only geometry).
  return in_stroke_ && (!stroke_.empty() || !stroke_geometry_.empty() || !stroke_faces_.empty() ||
                        mesh_.vertex_count() != stroke_vertex_count_ || mesh_.face_count() != stroke_face_count_ ||
                        mesh_.uvs.size() != stroke_uv_count_);
}
bool Canvas::can_redo() const { return !in_stroke_ && history_.can_redo(); }

const ChangeSet& Canvas::undo() {
  end_stroke();
  changes_.clear();
  if (const MeshDelta* step = history_.undo(mesh_)) {
    const bool structural = step->changes_counts(mesh_) || !step->triangle_faces.empty();
    refresh_geometry(*step, structural);
    changes_from_delta(*step, structural);
  }
  return changes_;
}

const ChangeSet& Canvas::redo() {
  end_stroke();
  changes_.clear();
  if (const MeshDelta* step = history_.redo(mesh_)) {
    const bool structural = step->changes_counts(mesh_) || !step->triangle_faces.empty();
    refresh_geometry(*step, structural);
    changes_from_delta(*step, structural);
  }
  return changes_;
}

void Canvas::replace_history(UndoHistory history) {
  end_stroke();
  history_ = std::move(history);
}

const ChangeSet& Canvas::record_edit(MeshDelta previous) {
  end_stroke();
  validate_delta(mesh_, previous);
  changes_.clear();
  const bool structural = previous.changes_counts(mesh_) || !previous.triangle_faces.empty();
  refresh_geometry(previous, structural);
  changes_from_delta(previous, structural);
  if (!previous.is_noop(mesh_)) history_.push(std::move(previous));
  return changes_;
}

void Canvas::refresh_geometry(const MeshDelta& delta, bool structural) {
  // The delta holds the values the index still has (its counts are those before the change): every index
  // follows the change incrementally.
  grow_scratch();
  for (std::size_t i = 0; i < delta.geometry_vertices.size(); ++i)
    voxels_->move_vertex(delta.geometry_vertices[i], delta.positions[i]);
  const std::size_t vertices = mesh_.vertex_count(), faces = mesh_.face_count();
  for (std::size_t v = vertices; v < delta.vertex_count; ++v)
    voxels_->remove_vertex(static_cast<std::uint32_t>(v), delta.tail.positions[v - vertices]);
  for (std::size_t v = delta.vertex_count; v < vertices; ++v) voxels_->add_vertex(static_cast<std::uint32_t>(v));
  ray_faces_.clear();
  if (structural) {
    std::vector<EditableTopology::FaceChange> face_changes;
    face_changes.reserve(delta.triangle_faces.size() +
                         (std::max(faces, delta.face_count) - std::min(faces, delta.face_count)));
    for (std::size_t i = 0; i < delta.triangle_faces.size(); ++i)
      face_changes.push_back({delta.triangle_faces[i], delta.triangles[i]});
    for (std::size_t f = faces; f < delta.face_count; ++f)
      face_changes.push_back({static_cast<std::uint32_t>(f), delta.tail.triangles[f - faces]});
    for (std::size_t f = delta.face_count; f < faces; ++f)
      face_changes.push_back({static_cast<std::uint32_t>(f), std::nullopt});
    topology_->apply(mesh_, face_changes);
    for (const EditableTopology::FaceChange& c : face_changes) ray_faces_.push_back(c.face);
  }
  note_edges_of(delta.geometry_vertices);
  for (auto v = static_cast<std::uint32_t>(delta.vertex_count); v < mesh_.vertex_count(); ++v) {
    const std::uint32_t appended[] = {v};
    note_edges_of(appended);
  }
  if (!surface_) return;
  for (const std::uint32_t v : delta.geometry_vertices)
    for (const std::uint32_t f : topology_->faces(v)) ray_faces_.push_back(f);
  surface_->update_faces(ray_faces_);
}

void Canvas::changes_from_delta(const MeshDelta& delta, bool structural) {
  const std::uint32_t generation = next_generation();
  const auto add = [&](const std::vector<std::uint32_t>& vertices) {
    for (const std::uint32_t v : vertices) {
      if (v >= mesh_.vertex_count() || vertex_stamp_[v] == generation) continue;
      vertex_stamp_[v] = generation;
      changes_.vertices.push_back(v);
    }
  };
  add(delta.color_vertices);
  add(delta.material_vertices);
  add(delta.geometry_vertices);
  for (auto v = static_cast<std::uint32_t>(delta.vertex_count); v < mesh_.vertex_count(); ++v) {
    vertex_stamp_[v] = generation;
    changes_.vertices.push_back(v);
  }
  changes_.geometry = !delta.geometry_vertices.empty() || delta.vertex_count != mesh_.vertex_count();
  changes_.topology = structural;
  collect_triangles(changes_, generation);
  // Rewritten and appended faces, even where none of their vertices changed (the journal and the renderer
  // need every face whose indices differ).
  const auto add_face = [&](std::uint32_t f) {
    if (f >= mesh_.face_count() || face_stamp_[f] == generation) return;
    face_stamp_[f] = generation;
    changes_.triangles.push_back(f);
  };
  for (const std::uint32_t f : delta.triangle_faces) add_face(f);
  for (auto f = static_cast<std::uint32_t>(delta.face_count); f < mesh_.face_count(); ++f) add_face(f);
}

ChangeSet paint_sample(Mesh& mesh, const Brush& brush, const BrushPose& sensor_pose,
                       const std::optional<BrushPose>& previous) {
  CanvasOptions options;
  options.undo_budget_bytes = 0;  // nothing to undo in a one-shot
  Canvas canvas(mesh, brush, options);
  canvas.begin_stroke();
  canvas.apply_pressure(sensor_pose.force);
  const BrushPose to = canvas.glued(sensor_pose);
  const BrushPose from = previous ? canvas.glued(*previous) : to;
  ChangeSet changes = canvas.paint_segment(from, to);
  canvas.end_stroke();
  return changes;
}

}  // namespace scanpaint::paint
