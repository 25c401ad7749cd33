// core/sampling.h: points uniform by area, on their triangles, never on degenerate ones.

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "core/sampling.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

// Two triangles of area 1/2 and 3/2, and a zero-area sliver between them.
Mesh unequal_triangles() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 0, 0}, {8, 0, 0}, {5, 1, 0}, {9, 9, 9}};
  m.triangles = {{0, 1, 2}, {0, 1, 1}, {3, 4, 5}, {6, 6, 6}};
  return m;
}

TEST(SurfaceSampler, DrawsTrianglesInProportionToArea) {
  const Mesh m = unequal_triangles();
  const auto points = sample_surface(m, 40000, 5);
  std::size_t counts[4] = {};
  for (const auto& p : points) ++counts[p.triangle];
  EXPECT_EQ(counts[1], 0u);
  EXPECT_EQ(counts[3], 0u);
  // Expected share 0.25 and 0.75; the binomial standard deviation at n = 40000 is 0.0022.
  EXPECT_NEAR(static_cast<double>(counts[0]) / 40000.0, 0.25, 0.012);
  EXPECT_NEAR(static_cast<double>(counts[2]) / 40000.0, 0.75, 0.012);
}

TEST(SurfaceSampler, PointsLieOnTheirTrianglesUniformly) {
  const Mesh m = unequal_triangles();
  const auto points = sample_surface(m, 20000, 9);
  std::size_t lower_left = 0, first = 0;
  for (const auto& p : points) {
    const auto& t = m.triangles[p.triangle];
    const Vec3d rebuilt = p.barycentric[0] * m.positions[t[0]].cast<double>() +
                          p.barycentric[1] * m.positions[t[1]].cast<double>() +
                          p.barycentric[2] * m.positions[t[2]].cast<double>();
    EXPECT_LT((rebuilt - p.position).norm(), 1e-12);
    EXPECT_GE(p.barycentric.minCoeff(), 0.0);
    EXPECT_NEAR(p.barycentric.sum(), 1.0, 1e-12);
    EXPECT_NEAR(p.normal.z(), 1.0, 1e-12);
    if (p.triangle == 0) {
      ++first;
      // The sub-triangle x + y < 0.5 holds a quarter of the unit right triangle's area.
      if (p.position.x() + p.position.y() < 0.5) ++lower_left;
    }
  }
  EXPECT_NEAR(static_cast<double>(lower_left) / static_cast<double>(first), 0.25, 0.03);
}

TEST(SurfaceSampler, RejectsMeshesWithoutArea) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}};
  m.triangles = {{0, 1, 1}};
  EXPECT_THROW(SurfaceSampler{m}, InvalidInput);
  m.triangles = {{0, 1, 5}};
  EXPECT_THROW(SurfaceSampler{m}, InvalidInput);
}

TEST(SurfaceSampler, SphereSamplesAreOnTheSurfaceAndBalanced) {
  const Mesh sphere = scanpaint::test::icosphere(3);
  const auto points = sample_surface(sphere, 20000, 2);
  Vec3d mean = Vec3d::Zero();
  for (const auto& p : points) {
    EXPECT_LE(p.position.norm(), 1.0 + 1e-6);
    EXPECT_GT(p.position.norm(), 0.98);
    mean += p.position;
  }
  mean /= static_cast<double>(points.size());
  EXPECT_LT(mean.norm(), 0.03);
}

}  // namespace
}  // namespace scanpaint
