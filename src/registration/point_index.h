#pragma once
// A static k-d tree over a fixed point set: exact nearest-neighbour queries in O(log n) expected time.
// The registration keeps one over a fixed-size, area-weighted sample of the mesh surface (the surface
// summary), so that the broad orientation search costs the same on a 70k-triangle and an 18M-triangle mesh.

#include <cstdint>
#include <span>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::registration {

class PointIndex {
 public:
  PointIndex() = default;
  //! Builds the tree (O(n log n)); the points are kept, reordered, with their original indices.
  explicit PointIndex(std::span<const Vec3f> points);

  struct Nearest {
    std::uint32_t index = 0;        //!< into the points given to the constructor
    float distance_squared = 0;
  };
  //! The point nearest p (ties: any of them). The index must not be empty.
  Nearest nearest(const Vec3f& p) const;

  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }

 private:
  void build(std::size_t begin, std::size_t end);
  void search(std::size_t begin, std::size_t end, const Vec3f& p, Nearest& best) const;

  std::vector<Vec3f> points_;          // in tree order: the median of each range at its middle
  std::vector<std::uint32_t> index_;   // original index of each
  std::vector<std::uint8_t> axis_;     // split axis of the node at each middle
};

}  // namespace scanpaint::registration
