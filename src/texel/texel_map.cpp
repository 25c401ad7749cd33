#include "texel/texel_map.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>

#include "core/errors.h"
#include "core/memory.h"

namespace scanpaint::texel {
namespace {

using Vec2d = Eigen::Vector2d;

double cross2(const Vec2d& a, const Vec2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// A face's UV triangle in pixel space: column u * width, row (1 - v) * height (texel centres at k + 0.5).
struct PixelTriangle {
  Vec2d p[3];
  double area2 = 0;  // signed, twice the area
};

PixelTriangle pixel_triangle(const Mesh& mesh, std::size_t f, int width, int height) {
  PixelTriangle t;
  for (int k = 0; k < 3; ++k) {
    const Vec2f& uv = mesh.uvs[mesh.uv_triangles[f][k]];
    t.p[k] = Vec2d(static_cast<double>(uv.x()) * width, (1.0 - static_cast<double>(uv.y())) * height);
  }
  t.area2 = cross2(t.p[1] - t.p[0], t.p[2] - t.p[0]);
  return t;
}

// Barycentrics (w1, w2) of c when it lies in the closed triangle; nullopt otherwise. At a corner the weights
// are exactly 0 and 1, so a texel centred on a vertex's UV shows exactly that vertex's position.
std::optional<Vec2d> inside_weights(const PixelTriangle& t, const Vec2d& c) {
  const double w0 = cross2(t.p[1] - c, t.p[2] - c) / t.area2;
  const double w1 = cross2(t.p[2] - c, t.p[0] - c) / t.area2;
  const double w2 = cross2(t.p[0] - c, t.p[1] - c) / t.area2;
  if (w0 < 0.0 || w1 < 0.0 || w2 < 0.0) return std::nullopt;
  return Vec2d(w1, w2);
}

// The closest point of the triangle's boundary to c (c outside the triangle): squared distance and the
// barycentrics (w1, w2) of that point.
std::pair<double, Vec2d> closest_on_boundary(const PixelTriangle& t, const Vec2d& c) {
  double best = std::numeric_limits<double>::infinity();
  Vec2d weights(0, 0);
  for (int k = 0; k < 3; ++k) {
    const Vec2d& a = t.p[k];
    const Vec2d& b = t.p[(k + 1) % 3];
    const Vec2d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double s = len2 > 0.0 ? std::clamp((c - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double d2 = (a + s * ab - c).squaredNorm();
    if (d2 < best) {
      best = d2;
      double w[3] = {0, 0, 0};
      w[k] = 1.0 - s;
      w[(k + 1) % 3] = s;
      weights = Vec2d(w[1], w[2]);
    }
  }
  return {best, weights};
}

struct TileBuild {
  std::vector<std::uint32_t> face;
  std::vector<Vec2f> barycentric;
  std::vector<TexelKind> kind;
  std::uint32_t covered = 0, gutter = 0;
};

}  // namespace

std::size_t TexelMap::memory_bytes() const {
  std::size_t bytes = capacity_bytes(textures_) + capacity_bytes(tile_slots_) + capacity_bytes(tiles_) +
                      capacity_bytes(blocks_) + capacity_bytes(nodes_);
  for (const TexelTile& t : tiles_)
    bytes += capacity_bytes(t.face) + capacity_bytes(t.barycentric) + capacity_bytes(t.point) + capacity_bytes(t.kind) +
             capacity_bytes(t.own) + capacity_bytes(t.gutter_sources);
  return bytes;
}

std::uint32_t TexelMap::tile_index(std::size_t texture, int tx, int ty) const {
  if (texture >= textures_.size()) return kNoTexel;
  const TextureInfo& info = textures_[texture];
  if (tx < 0 || ty < 0 || tx >= info.tiles_x || ty >= info.tiles_y) return kNoTexel;
  return tile_slots_[info.first_slot + static_cast<std::size_t>(ty) * info.tiles_x + tx];
}

const TexelTile* TexelMap::tile_at(std::size_t texture, int tx, int ty) const {
  const std::uint32_t i = tile_index(texture, tx, ty);
  return i == kNoTexel ? nullptr : &tiles_[i];
}

TexelKind TexelMap::kind(std::size_t texture, int x, int y) const {
  if (texture >= textures_.size() || x < 0 || y < 0 || x >= textures_[texture].width || y >= textures_[texture].height)
    return TexelKind::empty;
  const TexelTile* tile = tile_at(texture, x / kTileSize, y / kTileSize);
  if (!tile) return TexelKind::empty;
  return tile->kind[static_cast<std::size_t>(y % kTileSize) * kTileSize + x % kTileSize];
}

TexelMap build_texel_map(const Mesh& mesh, const TexelMapOptions& options) {
  mesh.validate();
  if (!mesh.has_uvs()) throw InvalidInput("texel map: the mesh has no texture coordinates");
  if (!mesh.has_textures()) throw InvalidInput("texel map: the mesh has no texture");
  if (options.gutter < 0 || options.gutter > kTileSize - 2)
    throw InvalidInput("texel map: gutter must be 0.." + std::to_string(kTileSize - 2) + " texels, got " +
                       std::to_string(options.gutter));
  for (std::size_t i = 0; i < mesh.textures.size(); ++i) {
    const Texture& t = mesh.textures[i];
    if (t.width <= 0 || t.height <= 0 || t.texels.size() != t.texel_count())
      throw InvalidInput("texel map: texture " + std::to_string(i) + " has no texels or the wrong number");
  }
  if (mesh.face_count() >= kNoFace) throw InvalidInput("texel map: too many faces for 32-bit indices");

  TexelMap map;
  map.gutter_ = options.gutter;
  const int g = options.gutter;
  std::uint32_t slots = 0;
  for (const Texture& t : mesh.textures) {
    TexelMap::TextureInfo info;
    info.width = t.width;
    info.height = t.height;
    info.tiles_x = (t.width + kTileSize - 1) / kTileSize;
    info.tiles_y = (t.height + kTileSize - 1) / kTileSize;
    info.first_slot = slots;
    slots += static_cast<std::uint32_t>(info.tiles_x * info.tiles_y);
    map.textures_.push_back(info);
  }

  // Bin faces into the tiles their UV box (grown by the gutter) meets: a CSR from tile slot to faces in
  // increasing order, so that the lowest face wins a texel without sorting.
  struct TexelRange {
    int x0, x1, y0, y1;  // inclusive texel range, empty when x0 > x1
  };
  const auto texel_range = [&](std::size_t f) {
    const TexelMap::TextureInfo& info = map.textures_[mesh.face_texture(f)];
    const PixelTriangle t = pixel_triangle(mesh, f, info.width, info.height);
    double lo[2] = {t.p[0].x(), t.p[0].y()}, hi[2] = {lo[0], lo[1]};
    for (int k = 1; k < 3; ++k)
      for (int a = 0; a < 2; ++a) {
        lo[a] = std::min(lo[a], t.p[k][a]);
        hi[a] = std::max(hi[a], t.p[k][a]);
      }
    const auto first = [&](double v, int n) { return static_cast<int>(std::clamp(std::ceil(v - g - 0.5), 0.0, double(n))); };
    const auto last = [&](double v, int n) { return static_cast<int>(std::clamp(std::floor(v + g - 0.5), -1.0, double(n - 1))); };
    if (t.area2 == 0.0 || !std::isfinite(t.area2)) return TexelRange{0, -1, 0, -1};
    return TexelRange{first(lo[0], info.width), last(hi[0], info.width), first(lo[1], info.height),
                      last(hi[1], info.height)};
  };
  std::vector<std::uint32_t> offsets(static_cast<std::size_t>(slots) + 1, 0);
  const auto for_each_tile_of = [&](std::size_t f, auto&& fn) {
    const TexelRange r = texel_range(f);
    if (r.x0 > r.x1 || r.y0 > r.y1) return;
    const TexelMap::TextureInfo& info = map.textures_[mesh.face_texture(f)];
    for (int ty = r.y0 / kTileSize; ty <= r.y1 / kTileSize; ++ty)
      for (int tx = r.x0 / kTileSize; tx <= r.x1 / kTileSize; ++tx)
        fn(info.first_slot + static_cast<std::uint32_t>(ty * info.tiles_x + tx));
  };
  for (std::size_t f = 0; f < mesh.face_count(); ++f) for_each_tile_of(f, [&](std::uint32_t s) { ++offsets[s + 1]; });
  for (std::size_t s = 0; s < slots; ++s) offsets[s + 1] += offsets[s];
  std::vector<std::uint32_t> binned(offsets.back());
  {
    std::vector<std::uint32_t> cursor(offsets.begin(), offsets.end() - 1);
    for (std::size_t f = 0; f < mesh.face_count(); ++f)
      for_each_tile_of(f, [&](std::uint32_t s) { binned[cursor[s]++] = static_cast<std::uint32_t>(f); });
  }

  // Each tile on its own (in parallel): the lowest face whose closed UV triangle holds the texel centre, else
  // the nearest UV triangle within the gutter (the lowest face on a tie).
  std::vector<std::uint32_t> slot_texture(slots);
  for (std::size_t i = 0; i < map.textures_.size(); ++i) {
    const TexelMap::TextureInfo& info = map.textures_[i];
    std::fill_n(slot_texture.begin() + info.first_slot, info.tiles_x * info.tiles_y, static_cast<std::uint32_t>(i));
  }
  std::vector<TileBuild> built(slots);
  const double g2 = static_cast<double>(g) * g;
  tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, slots, 16), [&](const tbb::blocked_range<std::uint32_t>& range) {
    std::vector<double> gutter_distance(kTileTexels);
    for (std::uint32_t s = range.begin(); s < range.end(); ++s) {
      if (offsets[s] == offsets[s + 1]) continue;
      const TexelMap::TextureInfo& info = map.textures_[slot_texture[s]];
      const int local = static_cast<int>(s - info.first_slot);
      const int x0 = (local % info.tiles_x) * kTileSize, y0 = (local / info.tiles_x) * kTileSize;
      TileBuild b;
      b.face.assign(kTileTexels, kNoFace);
      b.barycentric.assign(kTileTexels, Vec2f::Zero());
      b.kind.assign(kTileTexels, TexelKind::empty);
      std::fill(gutter_distance.begin(), gutter_distance.end(), std::numeric_limits<double>::infinity());
      for (std::uint32_t i = offsets[s]; i < offsets[s + 1]; ++i) {
        const std::uint32_t f = binned[i];
        const PixelTriangle t = pixel_triangle(mesh, f, info.width, info.height);
        const TexelRange r = texel_range(f);
        for (int y = std::max(r.y0, y0); y <= std::min(r.y1, y0 + kTileSize - 1); ++y) {
          for (int x = std::max(r.x0, x0); x <= std::min(r.x1, x0 + kTileSize - 1); ++x) {
            const std::size_t e = static_cast<std::size_t>(y - y0) * kTileSize + (x - x0);
            if (b.kind[e] == TexelKind::covered) continue;  // a lower face holds it
            const Vec2d c(x + 0.5, y + 0.5);
            if (const std::optional<Vec2d> w = inside_weights(t, c)) {
              b.kind[e] = TexelKind::covered;
              b.face[e] = f;
              b.barycentric[e] = w->cast<float>();
              continue;
            }
            if (g == 0) continue;
            const auto [d2, w] = closest_on_boundary(t, c);
            if (d2 <= g2 && d2 < gutter_distance[e]) {
              gutter_distance[e] = d2;
              b.kind[e] = TexelKind::gutter;
              b.face[e] = f;
              b.barycentric[e] = w.cast<float>();
            }
          }
        }
      }
      for (const TexelKind k : b.kind) {
        b.covered += k == TexelKind::covered;
        b.gutter += k == TexelKind::gutter;
      }
      if (b.covered + b.gutter > 0) built[s] = std::move(b);
    }
  });

  map.tile_slots_.assign(slots, kNoTexel);
  for (std::uint32_t s = 0; s < slots; ++s) {
    TileBuild& b = built[s];
    if (b.covered + b.gutter == 0) continue;
    const TexelMap::TextureInfo& info = map.textures_[slot_texture[s]];
    const int local = static_cast<int>(s - info.first_slot);
    TexelTile tile;
    tile.texture = slot_texture[s];
    tile.x0 = (local % info.tiles_x) * kTileSize;
    tile.y0 = (local / info.tiles_x) * kTileSize;
    tile.face = std::move(b.face);
    tile.barycentric = std::move(b.barycentric);
    tile.kind = std::move(b.kind);
    tile.covered = b.covered;
    tile.gutter = b.gutter;
    map.tile_slots_[s] = static_cast<std::uint32_t>(map.tiles_.size());
    map.covered_ += b.covered;
    map.gutter_count_ += b.gutter;
    map.tiles_.push_back(std::move(tile));
  }
  built.clear();
  built.shrink_to_fit();

  // Points, and each gutter texel's nearest covered texel (squared distance between centres; the lowest row,
  // then column, on a tie), searched in a window a little wider than the gutter.
  const int reach = g + 2;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, map.tiles_.size(), 8), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      TexelTile& tile = map.tiles_[i];
      const TexelMap::TextureInfo& info = map.textures_[tile.texture];
      tile.point.assign(kTileTexels, Vec3f::Zero());
      for (int e = 0; e < kTileTexels; ++e) {
        if (tile.kind[e] == TexelKind::empty) continue;
        tile.point[e] = interpolated_point(mesh, tile.face[e], tile.barycentric[e]);
        if (tile.kind[e] != TexelKind::gutter) continue;
        const int x = tile.x0 + e % kTileSize, y = tile.y0 + e / kTileSize;
        std::uint32_t best = kNoTexel;
        int best_d2 = std::numeric_limits<int>::max();
        for (int yy = std::max(0, y - reach); yy <= std::min(info.height - 1, y + reach); ++yy)
          for (int xx = std::max(0, x - reach); xx <= std::min(info.width - 1, x + reach); ++xx) {
            const int d2 = (xx - x) * (xx - x) + (yy - y) * (yy - y);
            if (d2 >= best_d2 || map.kind(tile.texture, xx, yy) != TexelKind::covered) continue;
            best_d2 = d2;
            best = static_cast<std::uint32_t>(yy) * static_cast<std::uint32_t>(info.width) + static_cast<std::uint32_t>(xx);
          }
        tile.gutter_sources.push_back({static_cast<std::uint16_t>(e), best});
      }
      tile.own.assign(kTileTexels, 0);
      for (int e = 0; e < kTileTexels; ++e) tile.own[e] = tile.kind[e] == TexelKind::covered;
      for (const TexelTile::GutterSource& gs : tile.gutter_sources)
        if (gs.source == kNoTexel) tile.own[gs.entry] = 1;
      for (int e = 0; e < kTileTexels; ++e)
        if (tile.own[e]) tile.bounds.extend(tile.point[e]);
    }
  });

  // Blocks: the boxes of the points painted by their own point.
  for (std::uint32_t i = 0; i < map.tiles_.size(); ++i) {
    const TexelTile& tile = map.tiles_[i];
    for (int by = 0; by < kTileSize; by += kBlockSize)
      for (int bx = 0; bx < kTileSize; bx += kBlockSize) {
        Aabb box;
        for (int r = by; r < by + kBlockSize; ++r)
          for (int c = bx; c < bx + kBlockSize; ++c)
            if (tile.own[r * kTileSize + c]) box.extend(tile.point[r * kTileSize + c]);
        if (!box.empty()) map.blocks_.push_back({i, static_cast<std::uint16_t>(by * kTileSize + bx), box});
      }
  }
  map.build_index();
  return map;
}

void TexelMap::build_index() {
  nodes_.clear();
  if (blocks_.empty()) return;
  constexpr std::uint32_t kLeafBlocks = 4;
  nodes_.reserve(2 * blocks_.size() / kLeafBlocks + 2);
  struct Task {
    std::uint32_t node, first, count;
  };
  std::vector<Task> tasks;
  nodes_.push_back({});
  tasks.push_back({0, 0, static_cast<std::uint32_t>(blocks_.size())});
  const auto centre = [](const TexelBlock& b, int axis) { return b.bounds.min[axis] + b.bounds.max[axis]; };
  while (!tasks.empty()) {
    const Task task = tasks.back();
    tasks.pop_back();
    Aabb box, centres;
    for (std::uint32_t i = task.first; i < task.first + task.count; ++i) {
      box.extend(blocks_[i].bounds.min);
      box.extend(blocks_[i].bounds.max);
      centres.extend(0.5f * (blocks_[i].bounds.min + blocks_[i].bounds.max));
    }
    nodes_[task.node].bounds = box;
    if (task.count <= kLeafBlocks) {
      nodes_[task.node].first = task.first;
      nodes_[task.node].count = task.count;
      continue;
    }
    int axis = 0;
    const Vec3f extent = centres.extent();
    if (extent.y() > extent[axis]) axis = 1;
    if (extent.z() > extent[axis]) axis = 2;
    const std::uint32_t half = task.count / 2;
    const auto begin = blocks_.begin() + task.first;
    std::nth_element(begin, begin + half, begin + task.count, [&](const TexelBlock& a, const TexelBlock& b) {
      const float ca = centre(a, axis), cb = centre(b, axis);
      if (ca != cb) return ca < cb;
      return a.tile != b.tile ? a.tile < b.tile : a.first_entry < b.first_entry;
    });
    const auto left = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back({});
    nodes_.push_back({});
    nodes_[task.node].first = left;
    nodes_[task.node].count = 0;
    tasks.push_back({left, task.first, half});
    tasks.push_back({left + 1, task.first + half, task.count - half});
  }
}

}  // namespace scanpaint::texel
