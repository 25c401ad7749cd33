#include "texel/texel_canvas.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/errors.h"
#include "core/memory.h"
#include "core/voxel_hash.h"
#include "spatial/surface_query.h"

namespace scanpaint::texel {
namespace {

// As paint::Canvas: occlusion rays ignore hits within a quarter of the mean edge length of either end (the
// mean edge is the voxel hash's suggestion / 2.5), and below this many rays the test stays on this thread.
constexpr float kTexelOcclusionEpsilonEdges = 0.25f;
constexpr std::size_t kTexelParallelRays = 128;
// Below this many 8×8 blocks under the brush the containment tests stay on this thread.
constexpr std::size_t kTexelParallelBlocks = 64;
// Points of a shared edge tested against the volume by the flood fill.
constexpr int kEdgeSamples = 9;

}  // namespace

void TexelCanvas::validate_texel_brush(const paint::Brush& brush) {
  paint::validate_brush(brush);
  if (brush.displace) throw InvalidInput("texel painting: a displacement brush moves geometry; paint it on vertices");
  if (brush.channels.materials())
    throw InvalidInput("texel painting: only the colour channel can be painted on a texture (not specular or shininess)");
}

TexelCanvas::TexelCanvas(Mesh& mesh, const paint::Brush& brush, const TexelCanvasOptions& options)
    : mesh_(mesh), options_(options) {
  validate_texel_brush(brush);
  mesh_.validate();
  if (!mesh_.has_normals()) compute_vertex_normals(mesh_);
  map_ = build_texel_map(mesh_, options_.map);
  brush_ = brush;
  volume_ = paint::make_brush_volume(brush_.shape);
  sample_filter_ = brush_.filter;
  occlusion_epsilon_ = kTexelOcclusionEpsilonEdges * (VoxelHash::suggest_voxel_size(mesh_) / 2.5f);
  block_stamp_.assign(map_.blocks().size(), 0);
  face_stamp_.assign(mesh_.face_count(), 0);
  face_first_.assign(mesh_.face_count(), 0);
  face_count_.assign(mesh_.face_count(), 0);
  tile_stamp_.assign(map_.tiles().size(), 0);
  stroke_slot_.assign(map_.tiles().size(), 0);
  dirty_rect_.assign(map_.tiles().size(), Rect{0, 0, -1, -1});
  dirty_flag_.assign(map_.tiles().size(), 0);
}

TexelCanvas::~TexelCanvas() = default;

std::size_t TexelCanvas::memory_bytes() const {
  std::size_t bytes = map_.memory_bytes() + capacity_bytes(adjacency_offsets_) + capacity_bytes(adjacency_) +
                      capacity_bytes(block_stamp_) + capacity_bytes(face_stamp_) + capacity_bytes(tile_stamp_) +
                      capacity_bytes(inside_) + capacity_bytes(block_list_) + capacity_bytes(block_scratch_) + capacity_bytes(selected_) + capacity_bytes(pending_) +
                      capacity_bytes(face_first_) + capacity_bytes(face_count_) + capacity_bytes(by_face_) +
                      capacity_bytes(stroke_slot_) + capacity_bytes(dirty_rect_) + capacity_bytes(dirty_flag_);
  for (const auto* list : {&stroke_tiles_, &spare_tiles_})
    for (const StrokeTile& t : *list) bytes += capacity_bytes(t.start) + capacity_bytes(t.alpha);
  return bytes;
}

void TexelCanvas::set_brush(const paint::Brush& brush) {
  validate_texel_brush(brush);
  std::unique_ptr<paint::BrushVolume> volume = paint::make_brush_volume(brush.shape);
  end_stroke();
  brush_ = brush;
  volume_ = std::move(volume);
  size_factor_ = 1.0f;
  sample_filter_ = brush_.filter;
}

std::uint32_t TexelCanvas::next_generation() {
  if (++generation_ == 0) {
    std::fill(block_stamp_.begin(), block_stamp_.end(), 0u);
    std::fill(face_stamp_.begin(), face_stamp_.end(), 0u);
    std::fill(tile_stamp_.begin(), tile_stamp_.end(), 0u);
    generation_ = 1;
  }
  return generation_;
}

void TexelCanvas::begin_stroke() {
  end_stroke();
  in_stroke_ = true;
}

void TexelCanvas::end_stroke() {
  if (!in_stroke_) return;
  in_stroke_ = false;
  last_pose_.reset();
  // The undo step: the starting values of the tiles whose texels really changed.
  Step step;
  for (StrokeTile& t : stroke_tiles_) {
    const TexelTile& tile = map_.tiles()[t.tile];
    const Texture& texture = mesh_.textures[tile.texture];
    bool changed = false;
    for (int r = 0; r < kTileSize && tile.y0 + r < texture.height && !changed; ++r)
      for (int c = 0; c < kTileSize && tile.x0 + c < texture.width; ++c)
        if (texture.texels[static_cast<std::size_t>(tile.y0 + r) * texture.width + tile.x0 + c] != t.start[r * kTileSize + c]) {
          changed = true;
          break;
        }
    if (changed) {
      step.push_back({t.tile, std::move(t.start)});
      t.start = {};
    }
    spare_tiles_.push_back(std::move(t));
  }
  stroke_tiles_.clear();
  if (step.empty()) return;
  redo_.clear();
  history_bytes_ = 0;
  for (const Step& s : undo_) history_bytes_ += step_bytes(s);
  history_bytes_ += step_bytes(step);
  undo_.push_back(std::move(step));
  enforce_budget();
}

std::size_t TexelCanvas::step_bytes(const Step& step) {
  std::size_t bytes = step.capacity() * sizeof(TileDelta);
  for (const TileDelta& d : step) bytes += capacity_bytes(d.texels);
  return bytes;
}

void TexelCanvas::enforce_budget() {
  while (history_bytes_ > options_.undo_budget_bytes && !redo_.empty()) {
    history_bytes_ -= step_bytes(redo_.front());
    redo_.erase(redo_.begin());
  }
  while (history_bytes_ > options_.undo_budget_bytes && !undo_.empty()) {
    history_bytes_ -= step_bytes(undo_.front());
    undo_.pop_front();
  }
}

TexelCanvas::StrokeTile& TexelCanvas::stroke_tile(std::uint32_t tile) {
  const std::uint32_t slot = stroke_slot_[tile];
  if (slot < stroke_tiles_.size() && stroke_tiles_[slot].tile == tile) return stroke_tiles_[slot];
  StrokeTile t;
  if (!spare_tiles_.empty()) {
    t = std::move(spare_tiles_.back());
    spare_tiles_.pop_back();
  }
  t.tile = tile;
  t.start.resize(kTileTexels);
  t.alpha.assign(kTileTexels, 0.0f);
  const TexelTile& info = map_.tiles()[tile];
  const Texture& texture = mesh_.textures[info.texture];
  for (int r = 0; r < kTileSize && info.y0 + r < texture.height; ++r)
    for (int c = 0; c < kTileSize && info.x0 + c < texture.width; ++c)
      t.start[r * kTileSize + c] = texture.texels[static_cast<std::size_t>(info.y0 + r) * texture.width + info.x0 + c];
  stroke_slot_[tile] = static_cast<std::uint32_t>(stroke_tiles_.size());
  stroke_tiles_.push_back(std::move(t));
  return stroke_tiles_.back();
}

Rgba8& TexelCanvas::texel(std::uint32_t tile, int entry) {
  const TexelTile& info = map_.tiles()[tile];
  Texture& texture = mesh_.textures[info.texture];
  return texture.texels[static_cast<std::size_t>(info.y0 + entry / kTileSize) * texture.width + info.x0 + entry % kTileSize];
}

void TexelCanvas::note_change(std::uint32_t tile, int entry) {
  const int x = map_.tiles()[tile].x0 + entry % kTileSize, y = map_.tiles()[tile].y0 + entry / kTileSize;
  Rect& r = dirty_rect_[tile];
  if (!dirty_flag_[tile]) {
    dirty_flag_[tile] = 1;
    dirty_tiles_.push_back(tile);
    r = Rect{x, y, x, y};
  } else {
    r.x0 = std::min(r.x0, x);
    r.y0 = std::min(r.y0, y);
    r.x1 = std::max(r.x1, x);
    r.y1 = std::max(r.y1, y);
  }
  if (tile_stamp_[tile] != generation_) {
    tile_stamp_[tile] = generation_;
    changed_tiles_.push_back(tile);
  }
}

void TexelCanvas::note_tile_rect(std::uint32_t tile) {
  const TexelTile& info = map_.tiles()[tile];
  const Texture& texture = mesh_.textures[info.texture];
  note_change(tile, 0);
  note_change(tile, (std::min(kTileSize, texture.height - info.y0) - 1) * kTileSize + std::min(kTileSize, texture.width - info.x0) - 1);
}

std::vector<DirtyRect> TexelCanvas::take_dirty_rects() {
  std::vector<DirtyRect> rects;
  rects.reserve(dirty_tiles_.size());
  for (const std::uint32_t t : dirty_tiles_) {
    const Rect& r = dirty_rect_[t];
    rects.push_back({map_.tiles()[t].texture, r.x0, r.y0, r.x1 - r.x0 + 1, r.y1 - r.y0 + 1});
    dirty_flag_[t] = 0;
  }
  dirty_tiles_.clear();
  return rects;
}

paint::BrushPose TexelCanvas::glued(const paint::BrushPose& sensor_pose) {
  paint::validate_pose(sensor_pose, "brush pose");
  paint::BrushPose pose = sensor_pose;
  pose.orientation.normalize();
  if (brush_.glue) {
    if (!surface_) surface_ = std::make_unique<spatial::SurfaceQuery>(mesh_);
    if (const std::optional<spatial::ClosestPoint> closest = surface_->closest_point(pose.tip)) pose.tip = closest->point;
  }
  return pose;
}

void TexelCanvas::apply_pressure(float force) {
  // As paint::Canvas: the size in steps of 1/64, the alpha from the response.
  float factor = 1.0f;
  sample_filter_ = brush_.filter;
  if (brush_.pressure && force >= 0.0f) {
    const float response = brush_.pressure->response(force);
    if (const auto& r = brush_.pressure->radius) factor = std::max(1.0f, std::round(r->at(response) * 64.0f)) / 64.0f;
    if (const auto& a = brush_.pressure->alpha) sample_filter_.alpha = std::clamp(a->at(response), 0.0f, 1.0f);
  }
  if (factor != size_factor_) {
    volume_ = paint::make_brush_volume(paint::scaled_shape(brush_.shape, factor));
    size_factor_ = factor;
  }
}

const std::vector<std::uint32_t>& TexelCanvas::paint(const paint::BrushPose& sensor_pose) {
  apply_pressure(sensor_pose.force);
  const paint::BrushPose pose = glued(sensor_pose);
  if (!in_stroke_) begin_stroke();
  const paint::BrushPose from = last_pose_ ? *last_pose_ : pose;
  sweep_.assign(*volume_, from, pose);
  stats_ = TexelSampleStats{};
  stats_.substeps = sweep_.substeps();
  changed_tiles_.clear();
  collect_inside();
  if (brush_.fill == paint::Fill::flood) {
    flood_fill();
  } else {
    selected_.clear();
    for (std::uint32_t i = 0; i < inside_.size(); ++i)
      if (inside_[i].facing) selected_.push_back(i);
    stats_.filled = inside_.size();
  }
  weigh_paint();
  if (brush_.occlusion == paint::Occlusion::visible) apply_occlusion();
  next_generation();  // tile stamps of this sample's changes
  lay_paint();
  dilate_near_changed();
  last_pose_ = pose;
  return changed_tiles_;
}

void TexelCanvas::collect_inside() {
  const std::uint32_t generation = next_generation();
  inside_.clear();
  const bool test_facing = brush_.occlusion != paint::Occlusion::none;
  const Vec3f start_direction = sweep_.from().direction();
  // As paint::Canvas::collect_inside: a normal far enough from perpendicular to the start direction faces
  // the same way all along the sweep.
  const float turn = sweep_.direction_turn_bound();
  const float chord = 2.0f * std::sin(0.5f * std::min(turn, 3.15f)) + 1e-5f;
  const float chord_squared = chord * chord;
  const std::vector<TexelTile>& tiles = map_.tiles();
  block_list_.clear();
  for (const Aabb& box : sweep_.covering_boxes()) {
    map_.for_each_block(box, [&](std::uint32_t b) {
      if (block_stamp_[b] == generation) return;
      block_stamp_[b] = generation;
      block_list_.push_back(b);
    });
  }
  // Each block's texels into its own stretch of the scratch (in parallel for many blocks), then compacted
  // in block order: the same list whatever the thread count.
  const std::size_t blocks = block_list_.size();
  block_scratch_.resize(blocks * kBlockSize * kBlockSize);
  block_found_.assign(blocks, 0);
  block_tested_.assign(blocks, 0);
  const auto test_blocks = [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const TexelBlock& block = map_.blocks()[block_list_[k]];
      const TexelTile& tile = tiles[block.tile];
      InsideTexel* out = block_scratch_.data() + k * kBlockSize * kBlockSize;
      std::uint32_t found = 0, tested = 0;
      for (int r = 0; r < kBlockSize; ++r)
        for (int c = 0; c < kBlockSize; ++c) {
          const int e = block.first_entry + r * kTileSize + c;
          if (!tile.own[e]) continue;
          ++tested;
          paint::BrushSweep::Hit hit;
          if (!sweep_.contains(tile.point[e], hit)) continue;
          bool facing = true;
          if (test_facing) {
            const Vec3f n = interpolated_normal(mesh_, tile.face[e], tile.barycentric[e]);
            const float start_dot = n.dot(start_direction);
            if (turn == 0.0f || start_dot * start_dot > chord_squared * n.squaredNorm()) {
              facing = start_dot < 0.0f;
            } else {
              facing = n.dot(sweep_.direction_at(hit.s)) < 0.0f;
            }
          }
          out[found++] = {block.tile, static_cast<std::uint16_t>(e), facing, hit.s, hit.tip_distance};
        }
      block_found_[k] = found;
      block_tested_[k] = tested;
    }
  };
  if (blocks < kTexelParallelBlocks) {
    test_blocks(0, blocks);
  } else {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, kTexelParallelBlocks / 4),
                      [&](const tbb::blocked_range<std::size_t>& r) { test_blocks(r.begin(), r.end()); });
  }
  std::size_t candidates = 0;
  for (std::size_t k = 0; k < blocks; ++k) {
    candidates += block_tested_[k];
    const InsideTexel* in = block_scratch_.data() + k * kBlockSize * kBlockSize;
    inside_.insert(inside_.end(), in, in + block_found_[k]);
  }
  stats_.candidates = candidates;
  stats_.in_volume = inside_.size();
}

void TexelCanvas::ensure_face_adjacency() {
  if (!adjacency_offsets_.empty()) return;
  // Faces sharing an edge: sort the edges (lower vertex, higher vertex, face) and link each run.
  struct EdgeRecord {
    std::uint32_t a, b, face;
  };
  std::vector<EdgeRecord> edges;
  edges.reserve(3 * mesh_.face_count());
  for (std::uint32_t f = 0; f < mesh_.face_count(); ++f) {
    const Triangle& t = mesh_.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a != b) edges.push_back({std::min(a, b), std::max(a, b), f});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const EdgeRecord& x, const EdgeRecord& y) {
    return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.face < y.face;
  });
  std::vector<std::pair<std::uint32_t, std::uint32_t>> links;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
    for (std::size_t p = i; p < j; ++p)
      for (std::size_t q = i; q < j; ++q)
        if (edges[p].face != edges[q].face) links.push_back({edges[p].face, edges[q].face});
    i = j;
  }
  std::sort(links.begin(), links.end());
  links.erase(std::unique(links.begin(), links.end()), links.end());
  adjacency_offsets_.assign(mesh_.face_count() + 1, 0);
  for (const auto& l : links) ++adjacency_offsets_[l.first + 1];
  for (std::size_t f = 0; f < mesh_.face_count(); ++f) adjacency_offsets_[f + 1] += adjacency_offsets_[f];
  adjacency_.resize(links.size());
  for (std::size_t i = 0; i < links.size(); ++i) adjacency_[i] = links[i].second;  // sorted by first: in place
}

bool TexelCanvas::edge_meets_volume(std::uint32_t a, std::uint32_t b) const {
  const Vec3f& pa = mesh_.positions[a];
  const Vec3f& pb = mesh_.positions[b];
  paint::BrushSweep::Hit hit;
  for (int k = 0; k < kEdgeSamples; ++k) {
    const float t = static_cast<float>(k) / (kEdgeSamples - 1);
    if (sweep_.contains(pa + t * (pb - pa), hit)) return true;
  }
  return false;
}

void TexelCanvas::seed_from_ray(const paint::BrushPose& pose, std::vector<std::uint32_t>& seeds) {
  // As paint::Canvas::seed_from_ray: the facing texel nearest the ray from the tip along the brush, then
  // nearest the tip along it, then the lowest (tile, entry).
  const Vec3f d = pose.direction();
  std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
  float best_off_ray = std::numeric_limits<float>::infinity(), best_along = 0;
  const auto key = [&](std::uint32_t i) { return (std::uint64_t{inside_[i].tile} << 16) | inside_[i].entry; };
  for (std::uint32_t i = 0; i < inside_.size(); ++i) {
    const InsideTexel& c = inside_[i];
    if (!c.facing) continue;
    const Vec3f w = map_.tiles()[c.tile].point[c.entry] - pose.tip;
    const float along = w.dot(d);
    const float off_ray = along > 0 ? std::max(0.0f, w.squaredNorm() - along * along) : w.squaredNorm();
    const bool better = best == std::numeric_limits<std::uint32_t>::max() || off_ray < best_off_ray ||
                        (off_ray == best_off_ray && (along < best_along || (along == best_along && key(i) < key(best))));
    if (better) {
      best = i;
      best_off_ray = off_ray;
      best_along = along;
    }
  }
  if (best != std::numeric_limits<std::uint32_t>::max()) seeds.push_back(best);
}

void TexelCanvas::flood_fill() {
  ensure_face_adjacency();
  // Inside texels grouped by face (counting sort), faces stamped with this generation.
  const std::uint32_t generation = next_generation();
  const std::vector<TexelTile>& tiles = map_.tiles();
  std::vector<std::uint32_t> faces;
  for (const InsideTexel& c : inside_) {
    const std::uint32_t f = tiles[c.tile].face[c.entry];
    if (face_stamp_[f] != generation) {
      face_stamp_[f] = generation;
      face_count_[f] = 0;
      faces.push_back(f);
    }
    ++face_count_[f];
  }
  std::uint32_t offset = 0;
  for (const std::uint32_t f : faces) {
    face_first_[f] = offset;
    offset += face_count_[f];
    face_count_[f] = 0;
  }
  by_face_.resize(inside_.size());
  for (std::uint32_t i = 0; i < inside_.size(); ++i) {
    const std::uint32_t f = tiles[inside_[i].tile].face[inside_[i].entry];
    by_face_[face_first_[f] + face_count_[f]++] = i;
  }
  std::vector<std::uint32_t> seeds;
  seed_from_ray(sweep_.to(), seeds);
  if (sweep_.from().tip != sweep_.to().tip || sweep_.from().orientation.coeffs() != sweep_.to().orientation.coeffs())
    seed_from_ray(sweep_.from(), seeds);
  // Breadth-first over faces; a reached face is re-stamped generation + 1 (the next generation is taken
  // below so that no other use collides with it).
  const std::uint32_t reached = next_generation();
  face_queue_.clear();
  for (const std::uint32_t s : seeds) {
    const std::uint32_t f = tiles[inside_[s].tile].face[inside_[s].entry];
    if (face_stamp_[f] == generation) {
      face_stamp_[f] = reached;
      face_queue_.push_back(f);
    }
  }
  for (std::size_t head = 0; head < face_queue_.size(); ++head) {
    const std::uint32_t f = face_queue_[head];
    const Triangle& t = mesh_.triangles[f];
    for (std::uint32_t i = adjacency_offsets_[f]; i < adjacency_offsets_[f + 1]; ++i) {
      const std::uint32_t g = adjacency_[i];
      if (face_stamp_[g] != generation) continue;  // no texel inside, or reached already
      // The shared edge: the two corners of f that g also uses.
      const Triangle& u = mesh_.triangles[g];
      std::uint32_t shared[3];
      int n = 0;
      for (const std::uint32_t v : t)
        if (std::find(u.begin(), u.end(), v) != u.end()) shared[n++] = v;
      if (n < 2 || !edge_meets_volume(shared[0], shared[1])) continue;
      face_stamp_[g] = reached;
      face_queue_.push_back(g);
    }
  }
  selected_.clear();
  std::size_t filled = 0;
  for (const std::uint32_t f : face_queue_) {
    filled += face_count_[f];
    for (std::uint32_t k = 0; k < face_count_[f]; ++k) {
      const std::uint32_t i = by_face_[face_first_[f] + k];
      if (inside_[i].facing) selected_.push_back(i);
    }
  }
  std::sort(selected_.begin(), selected_.end());
  stats_.filled = filled;
}

void TexelCanvas::weigh_paint() {
  const paint::ColorSource& source = *brush_.source;
  const float reach = volume_->reach();
  const std::vector<TexelTile>& tiles = map_.tiles();
  pending_.clear();
  for (const std::uint32_t slot : selected_) {
    const InsideTexel& c = inside_[slot];
    float alpha = paint::filter_alpha(sample_filter_, c.tip_distance, reach);
    const std::uint32_t record = stroke_slot_[c.tile];
    const float held =
        record < stroke_tiles_.size() && stroke_tiles_[record].tile == c.tile ? stroke_tiles_[record].alpha[c.entry] : 0.0f;
    if (!(alpha > held)) continue;
    const TexelTile& tile = tiles[c.tile];
    const Rgba8 paint = source.color_at(tile.face[c.entry], tile.point[c.entry]);
    if (paint.a != 255) alpha *= static_cast<float>(paint.a) / 255.0f;
    if (!(alpha > 0.0f) || !(alpha > held)) continue;
    pending_.push_back({slot, alpha, paint});
  }
}

void TexelCanvas::apply_occlusion() {
  if (!surface_) surface_ = std::make_unique<spatial::SurfaceQuery>(mesh_);
  const spatial::SurfaceQuery& query = *surface_;
  const std::size_t n = pending_.size();
  blocked_.assign(n, 0);
  const std::vector<TexelTile>& tiles = map_.tiles();
  const auto test = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const InsideTexel& c = inside_[pending_[i].slot];
      blocked_[i] = query.occluded(sweep_.tip_at(c.s), tiles[c.tile].point[c.entry], occlusion_epsilon_) ? 1 : 0;
    }
  };
  if (n < kTexelParallelRays) {
    test(0, n);
  } else {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kTexelParallelRays / 2),
                      [&](const tbb::blocked_range<std::size_t>& r) { test(r.begin(), r.end()); });
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (!blocked_[i]) pending_[kept++] = pending_[i];
  pending_.resize(kept);
  stats_.rays = n;
}

void TexelCanvas::lay_paint() {
  std::size_t changed = 0;
  for (const Pending& p : pending_) {
    const InsideTexel& c = inside_[p.slot];
    StrokeTile& record = stroke_tile(c.tile);
    record.alpha[c.entry] = p.alpha;
    const Rgba8 value = paint::composite(record.start[c.entry], p.paint, p.alpha);
    Rgba8& target = texel(c.tile, c.entry);
    if (value != target) {
      target = value;
      note_change(c.tile, c.entry);
      ++changed;
    }
  }
  stats_.painted = pending_.size();
  stats_.changed = changed;
}

bool TexelCanvas::dilate_tile(std::uint32_t tile_index) {
  const TexelTile& tile = map_.tiles()[tile_index];
  Texture& texture = mesh_.textures[tile.texture];
  bool any = false;
  for (const TexelTile::GutterSource& g : tile.gutter_sources) {
    if (g.source == kNoTexel) continue;
    const Rgba8 value = texture.texels[g.source];
    Rgba8& target = texel(tile_index, g.entry);
    if (target == value) continue;
    if (in_stroke_) stroke_tile(tile_index);  // keep the tile's starting values for undo
    texel(tile_index, g.entry) = value;
    note_change(tile_index, g.entry);
    ++stats_.dilated;
    any = true;
  }
  return any;
}

void TexelCanvas::dilate_near_changed() {
  // A gutter texel's source lies within gutter + 2 <= kTileSize texels: in its own tile or a neighbour.
  const std::size_t painted = changed_tiles_.size();
  std::vector<std::uint32_t> near;
  for (std::size_t i = 0; i < painted; ++i) {
    const TexelTile& tile = map_.tiles()[changed_tiles_[i]];
    const int tx = tile.x0 / kTileSize, ty = tile.y0 / kTileSize;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::uint32_t t = map_.tile_index(tile.texture, tx + dx, ty + dy);
        if (t != kNoTexel && !map_.tiles()[t].gutter_sources.empty()) near.push_back(t);
      }
  }
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());
  for (const std::uint32_t t : near) dilate_tile(t);
}

void TexelCanvas::dilate_all() {
  next_generation();
  changed_tiles_.clear();
  for (std::uint32_t t = 0; t < map_.tiles().size(); ++t) dilate_tile(t);
}

void TexelCanvas::swap_step(Step& step) {
  next_generation();
  changed_tiles_.clear();
  for (TileDelta& d : step) {
    const TexelTile& tile = map_.tiles()[d.tile];
    Texture& texture = mesh_.textures[tile.texture];
    for (int r = 0; r < kTileSize && tile.y0 + r < texture.height; ++r)
      for (int c = 0; c < kTileSize && tile.x0 + c < texture.width; ++c)
        std::swap(texture.texels[static_cast<std::size_t>(tile.y0 + r) * texture.width + tile.x0 + c], d.texels[r * kTileSize + c]);
    note_tile_rect(d.tile);
  }
}

const std::vector<std::uint32_t>& TexelCanvas::undo() {
  end_stroke();
  if (undo_.empty()) {
    changed_tiles_.clear();
    return changed_tiles_;
  }
  Step step = std::move(undo_.back());
  undo_.pop_back();
  swap_step(step);
  redo_.push_back(std::move(step));
  return changed_tiles_;
}

const std::vector<std::uint32_t>& TexelCanvas::redo() {
  end_stroke();
  if (redo_.empty()) {
    changed_tiles_.clear();
    return changed_tiles_;
  }
  Step step = std::move(redo_.back());
  redo_.pop_back();
  swap_step(step);
  undo_.push_back(std::move(step));
  return changed_tiles_;
}

}  // namespace scanpaint::texel
