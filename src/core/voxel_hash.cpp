#include "core/voxel_hash.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint {
namespace {

constexpr std::int32_t kKeyLimit = (1 << 20) - 1;  // 21 bits per axis, signed
constexpr std::uint64_t kKeyMask = (1ull << 21) - 1;

}  // namespace

std::uint64_t VoxelHash::pack(const Key& k) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x + (1 << 20))) & kKeyMask) |
         ((static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.y + (1 << 20))) & kKeyMask) << 21) |
         ((static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.z + (1 << 20))) & kKeyMask) << 42);
}

std::uint64_t VoxelHash::mix(std::uint64_t h) {
  // splitmix64 finalizer: neighbouring voxels land far apart in the table.
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

VoxelHash::Key VoxelHash::key_of(const Vec3f& p) const {
  auto axis = [this](float c) {
    const float k = std::floor(c * inv_voxel_size_);
    return static_cast<std::int32_t>(std::clamp(k, -static_cast<float>(kKeyLimit), static_cast<float>(kKeyLimit)));
  };
  return {axis(p.x()), axis(p.y()), axis(p.z())};
}

const VoxelHash::Slot* VoxelHash::find(std::uint64_t packed) const {
  if (slots_.empty()) return nullptr;
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = mix(packed) & mask;; i = (i + 1) & mask) {
    const Slot& s = slots_[i];
    if (s.key == packed) return &s;
    if (s.key == kEmpty) return nullptr;
  }
}

VoxelHash::Slot* VoxelHash::find_or_insert(std::uint64_t packed) {
  if (slots_.empty() || 2 * (occupied_ + 1) > slots_.size()) grow();
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = mix(packed) & mask;; i = (i + 1) & mask) {
    Slot& s = slots_[i];
    if (s.key == packed) return &s;
    if (s.key == kEmpty) {
      s.key = packed;
      s.begin = 0;
      s.count = 0;
      ++occupied_;
      return &s;
    }
  }
}

void VoxelHash::grow() {
  std::vector<Slot> old = std::move(slots_);
  slots_.assign(std::max<std::size_t>(16, old.size() * 2), Slot{});
  const std::size_t mask = slots_.size() - 1;
  for (const Slot& s : old) {
    if (s.key == kEmpty) continue;
    std::size_t i = mix(s.key) & mask;
    while (slots_[i].key != kEmpty) i = (i + 1) & mask;
    slots_[i] = s;
  }
}

VoxelHash::VoxelHash(const std::vector<Vec3f>& positions, float voxel_size)
    : positions_(&positions), voxel_size_(voxel_size), inv_voxel_size_(1.0f / voxel_size) {
  if (!(voxel_size > 0.0f) || !std::isfinite(voxel_size))
    throw InvalidInput("voxel size must be positive and finite, got " + std::to_string(voxel_size));
  const Aabb box = bounds(std::span<const Vec3f>(positions));
  if (!box.empty()) {
    const float reach = std::max(box.max.cwiseAbs().maxCoeff(), box.min.cwiseAbs().maxCoeff());
    if (!std::isfinite(reach)) throw InvalidInput("voxel hash: a position is not finite");
    if (reach * inv_voxel_size_ >= static_cast<float>(kKeyLimit))
      throw InvalidInput("voxel size " + std::to_string(voxel_size) + " is too small for coordinates up to " +
                         std::to_string(reach) + " (at most 2^20 voxels per axis from the origin)");
    min_key_ = key_of(box.min);
    max_key_ = key_of(box.max);
  }
  const auto n = static_cast<std::uint32_t>(positions.size());
  std::vector<std::uint64_t> keys(n);
  for (std::uint32_t v = 0; v < n; ++v) keys[v] = pack(key_of(positions[v]));

  // Pass 1: count per voxel. Scans are spatially coherent, so remember the last slot.
  std::uint64_t last_key = kEmpty;
  Slot* last = nullptr;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (keys[v] != last_key || !last) {
      last = find_or_insert(keys[v]);  // may grow the table, which only happens on a new key
      last_key = keys[v];
    }
    ++last->count;
  }
  // Prefix sum over slots, then pass 2 fills each voxel's list in vertex order.
  std::uint32_t running = 0;
  for (Slot& s : slots_) {
    if (s.key == kEmpty) continue;
    s.begin = running;
    running += s.count;
    s.count = 0;
  }
  entries_.resize(n);
  last_key = kEmpty;
  last = nullptr;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (keys[v] != last_key || !last) {
      last = const_cast<Slot*>(find(keys[v]));
      last_key = keys[v];
    }
    entries_[last->begin + last->count++] = v;
  }
}

float VoxelHash::suggest_voxel_size(const Mesh& mesh) {
  const std::size_t faces = mesh.triangles.size();
  double total = 0;
  std::size_t edges = 0;
  const std::size_t step = std::max<std::size_t>(1, faces / 20000);
  for (std::size_t f = 0; f < faces; f += step) {
    const Triangle& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a >= mesh.positions.size() || b >= mesh.positions.size()) continue;
      total += (mesh.positions[a] - mesh.positions[b]).norm();
      ++edges;
    }
  }
  float size = edges > 0 ? static_cast<float>(2.5 * total / static_cast<double>(edges)) : 0.0f;
  if (!(size > 0.0f) || !std::isfinite(size)) size = bounds(mesh).diagonal() / 64.0f;
  if (!(size > 0.0f) || !std::isfinite(size)) size = 1.0f;
  // Stay within the key range for far-off coordinates.
  const Aabb box = bounds(mesh);
  if (!box.empty()) {
    const float reach = std::max(box.max.cwiseAbs().maxCoeff(), box.min.cwiseAbs().maxCoeff());
    if (std::isfinite(reach)) size = std::max(size, 2.0f * reach / static_cast<float>(kKeyLimit));
  }
  return size;
}

std::size_t VoxelHash::memory_bytes() const {
  std::size_t bytes = slots_.capacity() * sizeof(Slot) + entries_.capacity() * sizeof(std::uint32_t);
  for (const auto& [key, list] : overflow_) bytes += sizeof(key) + sizeof(list) + list.capacity() * 4 + 16;
  return bytes;
}

void VoxelHash::query_radius(const Vec3f& center, float radius, std::vector<std::uint32_t>& out) const {
  for_each_in_radius(center, radius, [&](std::uint32_t v) { out.push_back(v); });
}

void VoxelHash::query_box(const Aabb& box, std::vector<std::uint32_t>& out) const {
  for_each_in_box(box, [&](std::uint32_t v) { out.push_back(v); });
}

std::optional<std::uint32_t> VoxelHash::nearest(const Vec3f& p, float max_distance) const {
  if (!positions_ || occupied_ == 0 || !p.allFinite()) return std::nullopt;
  const auto& pos = *positions_;
  float best_d2 = max_distance == std::numeric_limits<float>::infinity() ? max_distance : max_distance * max_distance;
  std::optional<std::uint32_t> best;
  auto consider = [&](std::uint32_t v) {
    const float d2 = (pos[v] - p).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && best && v < *best) || (d2 == best_d2 && !best)) {
      best_d2 = d2;
      best = v;
    }
  };
  const Key c = key_of(p);
  // Rings closer than the occupied box are empty: start at the box.
  const std::int32_t start = std::max({0, min_key_.x - c.x, c.x - max_key_.x, min_key_.y - c.y, c.y - max_key_.y,
                                       min_key_.z - c.z, c.z - max_key_.z});
  const std::int32_t last_ring = std::max({start, std::abs(c.x - min_key_.x), std::abs(c.x - max_key_.x),
                                           std::abs(c.y - min_key_.y), std::abs(c.y - max_key_.y),
                                           std::abs(c.z - min_key_.z), std::abs(c.z - max_key_.z)});
  std::size_t visited = 0;
  for (std::int32_t r = start; r <= last_ring; ++r) {
    // A voxel at Chebyshev ring r is at least (r - 1) * voxel_size from any point in voxel c.
    const float ring_min = static_cast<float>(std::max(0, r - 1)) * voxel_size_;
    if (best && ring_min * ring_min > best_d2) break;
    if (ring_min > max_distance) break;
    if (visited > 4 * occupied_ + 64) {
      // Far inside a large empty region: checking every occupied voxel is cheaper than more rings.
      for (const Slot& s : slots_) {
        if (s.key == kEmpty) continue;
        const Key k{static_cast<std::int32_t>(s.key & kKeyMask) - (1 << 20),
                    static_cast<std::int32_t>((s.key >> 21) & kKeyMask) - (1 << 20),
                    static_cast<std::int32_t>((s.key >> 42) & kKeyMask) - (1 << 20)};
        const Vec3f lo = Vec3f(static_cast<float>(k.x), static_cast<float>(k.y), static_cast<float>(k.z)) * voxel_size_;
        const Vec3f gap = (lo - p).cwiseMax(p - lo - Vec3f::Constant(voxel_size_)).cwiseMax(Vec3f::Zero());
        if (gap.squaredNorm() > best_d2) continue;
        for_each_in_voxel(s.key, consider);
      }
      return best;
    }
    const std::int32_t z0 = std::max(c.z - r, min_key_.z), z1 = std::min(c.z + r, max_key_.z);
    const std::int32_t y0 = std::max(c.y - r, min_key_.y), y1 = std::min(c.y + r, max_key_.y);
    const std::int32_t x0 = std::max(c.x - r, min_key_.x), x1 = std::min(c.x + r, max_key_.x);
    for (std::int32_t z = z0; z <= z1; ++z) {
      const bool z_face = std::abs(z - c.z) == r;
      for (std::int32_t y = y0; y <= y1; ++y) {
        const bool yz_face = z_face || std::abs(y - c.y) == r;
        if (yz_face) {
          for (std::int32_t x = x0; x <= x1; ++x) {
            ++visited;
            for_each_in_voxel(pack({x, y, z}), consider);
          }
        } else {
          // Only the two x faces of the shell.
          if (c.x - r >= min_key_.x) {
            ++visited;
            for_each_in_voxel(pack({c.x - r, y, z}), consider);
          }
          if (r > 0 && c.x + r <= max_key_.x) {
            ++visited;
            for_each_in_voxel(pack({c.x + r, y, z}), consider);
          }
        }
      }
    }
  }
  return best;
}

void VoxelHash::move_vertex(std::uint32_t v, const Vec3f& old_position) {
  SCANPAINT_CHECK(positions_ && v < positions_->size(), "move_vertex: vertex out of range");
  const std::uint64_t old_key = pack(key_of(old_position));
  const Key new_k = key_of((*positions_)[v]);
  const std::uint64_t new_key = pack(new_k);
  if (old_key == new_key) return;
  erase(v, old_key);
  add_vertex(v);
}

void VoxelHash::remove_vertex(std::uint32_t v, const Vec3f& position) {
  SCANPAINT_CHECK(positions_ != nullptr, "remove_vertex: empty hash");
  erase(v, pack(key_of(position)));
}

void VoxelHash::erase(std::uint32_t v, std::uint64_t packed) {
  bool removed = false;
  if (Slot* s = const_cast<Slot*>(find(packed))) {
    for (std::uint32_t i = 0; i < s->count; ++i) {
      if (entries_[s->begin + i] == v) {
        entries_[s->begin + i] = entries_[s->begin + s->count - 1];
        --s->count;
        removed = true;
        break;
      }
    }
  }
  if (!removed) {
    if (auto it = overflow_.find(packed); it != overflow_.end()) {
      auto& list = it->second;
      if (auto pos = std::find(list.begin(), list.end(), v); pos != list.end()) {
        *pos = list.back();
        list.pop_back();
        removed = true;
      }
      if (list.empty()) overflow_.erase(it);
    }
  }
  SCANPAINT_CHECK(removed, "voxel hash: vertex " + std::to_string(v) + " was not indexed at its old position");
}

void VoxelHash::add_vertex(std::uint32_t v) {
  SCANPAINT_CHECK(positions_ && v < positions_->size(), "add_vertex: vertex out of range");
  const Key k = key_of((*positions_)[v]);
  const std::uint64_t packed = pack(k);
  find_or_insert(packed);
  overflow_[packed].push_back(v);
  if (occupied_ == 1 && overflow_.size() == 1 && entries_.empty()) {
    min_key_ = max_key_ = k;
  } else {
    min_key_ = {std::min(min_key_.x, k.x), std::min(min_key_.y, k.y), std::min(min_key_.z, k.z)};
    max_key_ = {std::max(max_key_.x, k.x), std::max(max_key_.y, k.y), std::max(max_key_.z, k.z)};
  }
}

}  // namespace scanpaint
