#include "core/sampling.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint {

SurfaceSampler::SurfaceSampler(const Mesh& mesh) : mesh_(mesh) {
  cumulative_area_.reserve(mesh.triangles.size());
  double sum = 0;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    for (std::uint32_t v : t) {
      if (v >= mesh.positions.size()) {
        throw InvalidInput("sampling: triangle " + std::to_string(f) + " references vertex " + std::to_string(v) +
                           " of " + std::to_string(mesh.positions.size()));
      }
    }
    const Vec3d a = mesh.positions[t[0]].cast<double>();
    const Vec3d b = mesh.positions[t[1]].cast<double>();
    const Vec3d c = mesh.positions[t[2]].cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    if (std::isfinite(area)) sum += area;
    cumulative_area_.push_back(sum);
  }
  total_area_ = sum;
  if (!(total_area_ > 0)) throw InvalidInput("sampling: the mesh has no triangle of positive area");
}

SurfacePoint SurfaceSampler::sample(std::mt19937_64& rng) const {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  // upper_bound never lands on a zero-area triangle: its cumulative value equals its predecessor's.
  const double target = uniform(rng) * total_area_;
  auto it = std::upper_bound(cumulative_area_.begin(), cumulative_area_.end(), target);
  if (it == cumulative_area_.end()) --it;
  const auto f = static_cast<std::uint32_t>(it - cumulative_area_.begin());
  const Triangle& t = mesh_.triangles[f];
  const Vec3d a = mesh_.positions[t[0]].cast<double>();
  const Vec3d b = mesh_.positions[t[1]].cast<double>();
  const Vec3d c = mesh_.positions[t[2]].cast<double>();
  // The square-root warp makes (u, v) uniform over the triangle, not clustered at a corner.
  const double r1 = std::sqrt(uniform(rng));
  const double r2 = uniform(rng);
  SurfacePoint point;
  point.barycentric = Vec3d(1.0 - r1, r1 * (1.0 - r2), r1 * r2);
  point.position = point.barycentric[0] * a + point.barycentric[1] * b + point.barycentric[2] * c;
  point.normal = (b - a).cross(c - a).normalized();
  point.triangle = f;
  return point;
}

std::vector<SurfacePoint> sample_surface(const Mesh& mesh, std::size_t count, std::uint64_t seed) {
  const SurfaceSampler sampler(mesh);
  std::mt19937_64 rng(seed);
  std::vector<SurfacePoint> points;
  points.reserve(count);
  for (std::size_t i = 0; i < count; ++i) points.push_back(sampler.sample(rng));
  return points;
}

}  // namespace scanpaint
