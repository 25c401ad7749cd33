#pragma once
// The voxel hash of paper §3: space is cut into uniform cubic voxels, and each occupied voxel keeps the list
// of vertices inside it, found through a hash table keyed by voxel coordinates. Memory grows with the
// occupied voxels only (empty space costs nothing), and finding the vertices near a point costs a few hash
// look-ups.
//
// The hash refers to the caller's position array (it does not copy it): keep the vector alive and, after
// moving or appending vertices, tell the hash with move_vertex / add_vertex.

#include <cstdint>
#include <limits>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/mesh.h"

namespace scanpaint {

class VoxelHash {
 public:
  VoxelHash() = default;
  //! Indexes every position. voxel_size must be positive and finite (InvalidInput otherwise).
  VoxelHash(const std::vector<Vec3f>& positions, float voxel_size);

  //! A voxel edge giving a handful of vertices per occupied voxel on a scanned surface: about 2.5 times
  //! the mean edge length (from a sample of faces). Falls back to bounds/64 for meshes without faces.
  static float suggest_voxel_size(const Mesh& mesh);

  float voxel_size() const { return voxel_size_; }
  std::size_t occupied_voxels() const { return occupied_; }
  std::size_t memory_bytes() const;

  //! Calls fn(vertex) for every vertex with |p - center| <= radius.
  template <class Fn>
  void for_each_in_radius(const Vec3f& center, float radius, Fn&& fn) const;
  //! Calls fn(vertex) for every vertex inside the closed box.
  template <class Fn>
  void for_each_in_box(const Aabb& box, Fn&& fn) const;
  //! Calls fn(vertex) for every vertex in the voxels overlapping the box (a superset of the box's
  //! vertices; for callers that run their own exact containment test).
  template <class Fn>
  void for_each_candidate(const Aabb& box, Fn&& fn) const;

  //! Appends to out; order unspecified.
  void query_radius(const Vec3f& center, float radius, std::vector<std::uint32_t>& out) const;
  void query_box(const Aabb& box, std::vector<std::uint32_t>& out) const;
  //! The closest vertex to p within max_distance, or nullopt. Ties go to the lower index.
  std::optional<std::uint32_t> nearest(const Vec3f& p,
                                       float max_distance = std::numeric_limits<float>::infinity()) const;

  //! Vertex v has moved from old_position to its current position.
  void move_vertex(std::uint32_t v, const Vec3f& old_position);
  //! Vertex v (usually just appended) is not yet indexed; index it at its current position.
  void add_vertex(std::uint32_t v);
  //! Vertex v, indexed at `position`, leaves the index (before the position array drops it). Throws
  //! InternalError when it was not indexed there.
  void remove_vertex(std::uint32_t v, const Vec3f& position);

  struct Key {
    std::int32_t x, y, z;
    friend bool operator==(const Key&, const Key&) = default;
  };
  Key key_of(const Vec3f& p) const;

 private:
  struct Slot {
    std::uint64_t key = kEmpty;
    std::uint32_t begin = 0;
    std::uint32_t count = 0;
  };
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  static std::uint64_t pack(const Key& k);
  static std::uint64_t mix(std::uint64_t h);
  const Slot* find(std::uint64_t packed) const;
  Slot* find_or_insert(std::uint64_t packed);
  void grow();
  void erase(std::uint32_t v, std::uint64_t packed);
  template <class Fn>
  void for_each_in_voxel(std::uint64_t packed, Fn&& fn) const;

  const std::vector<Vec3f>* positions_ = nullptr;
  float voxel_size_ = 1.0f;
  float inv_voxel_size_ = 1.0f;
  std::vector<Slot> slots_;  // open addressing, power-of-two size, linear probing
  std::vector<std::uint32_t> entries_;  // vertex lists of all voxels, each voxel's list contiguous
  // Vertices added to a voxel after the build (incremental updates) live here, keyed by packed voxel key.
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> overflow_;
  std::size_t occupied_ = 0;
  Key min_key_{0, 0, 0}, max_key_{0, 0, 0};  // bounds of occupied voxels (grown, never shrunk)
};

// ---- template definitions ----

template <class Fn>
void VoxelHash::for_each_in_voxel(std::uint64_t packed, Fn&& fn) const {
  if (const Slot* s = find(packed)) {
    for (std::uint32_t i = 0; i < s->count; ++i) fn(entries_[s->begin + i]);
    if (!overflow_.empty()) {
      if (auto it = overflow_.find(packed); it != overflow_.end())
        for (std::uint32_t v : it->second) fn(v);
    }
  }
}

template <class Fn>
void VoxelHash::for_each_candidate(const Aabb& box, Fn&& fn) const {
  if (!positions_ || box.empty() || occupied_ == 0) return;
  Key lo = key_of(box.min), hi = key_of(box.max);
  lo = {std::max(lo.x, min_key_.x), std::max(lo.y, min_key_.y), std::max(lo.z, min_key_.z)};
  hi = {std::min(hi.x, max_key_.x), std::min(hi.y, max_key_.y), std::min(hi.z, max_key_.z)};
  for (std::int32_t z = lo.z; z <= hi.z; ++z)
    for (std::int32_t y = lo.y; y <= hi.y; ++y)
      for (std::int32_t x = lo.x; x <= hi.x; ++x) for_each_in_voxel(pack({x, y, z}), fn);
}

template <class Fn>
void VoxelHash::for_each_in_radius(const Vec3f& center, float radius, Fn&& fn) const {
  if (!(radius >= 0.0f)) return;
  Aabb box;
  box.min = center - Vec3f::Constant(radius);
  box.max = center + Vec3f::Constant(radius);
  const float r2 = radius * radius;
  const auto& pos = *positions_;
  for_each_candidate(box, [&](std::uint32_t v) {
    if ((pos[v] - center).squaredNorm() <= r2) fn(v);
  });
}

template <class Fn>
void VoxelHash::for_each_in_box(const Aabb& box, Fn&& fn) const {
  const auto& pos = *positions_;
  for_each_candidate(box, [&](std::uint32_t v) {
    const Vec3f& p = pos[v];
    if ((p.array() >= box.min.array()).all() && (p.array() <= box.max.array()).all()) fn(v);
  });
}

}  // namespace scanpaint
