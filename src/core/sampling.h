#pragma once
// Points drawn uniformly by area over a mesh's triangles: registration samples, the virtual Fastrak's hand.

#include <cstdint>
#include <random>
#include <vector>

#include "core/mesh.h"

namespace scanpaint {

struct SurfacePoint {
  Vec3d position = Vec3d::Zero();
  //! The unit normal of the triangle the point lies on (its winding's right-hand normal).
  Vec3d normal = Vec3d::UnitZ();
  std::uint32_t triangle = 0;
  //! Weights of the triangle's corners (sum 1).
  Vec3d barycentric = Vec3d(1.0 / 3, 1.0 / 3, 1.0 / 3);
};

//! Keeps a cumulative area table of the mesh so that repeated draws cost O(log faces). Degenerate
//! triangles (zero area) are never drawn. The mesh must outlive the sampler.
class SurfaceSampler {
 public:
  //! Throws InvalidInput when the mesh has no triangle of positive area or an index is out of range.
  explicit SurfaceSampler(const Mesh& mesh);

  SurfacePoint sample(std::mt19937_64& rng) const;
  double total_area() const { return total_area_; }

 private:
  const Mesh& mesh_;
  std::vector<double> cumulative_area_;
  double total_area_ = 0;
};

//! count points uniformly by area, from a generator seeded with seed. Throws as SurfaceSampler.
std::vector<SurfacePoint> sample_surface(const Mesh& mesh, std::size_t count, std::uint64_t seed);

}  // namespace scanpaint
