#include "spatial/triangle_distance.h"

#include <gtest/gtest.h>

#include <random>

namespace scanpaint::spatial {
namespace {

// Dense sampling of the triangle is the independent truth: the true minimum is never above the sampled one,
// and within the sampling step of it.
double sampled_distance(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c, int steps) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= steps; ++i) {
    for (int j = 0; i + j <= steps; ++j) {
      const double u = double(i) / steps, v = double(j) / steps;
      const Vec3d q = a.cast<double>() + u * (b - a).cast<double>() + v * (c - a).cast<double>();
      best = std::min(best, (q - p.cast<double>()).norm());
    }
  }
  return best;
}

TEST(TriangleDistance, AgreesWithDenseSamplingInEveryRegion) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> box(-1.0f, 1.0f);
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3f a(box(rng), box(rng), box(rng)), b(box(rng), box(rng), box(rng)), c(box(rng), box(rng), box(rng));
    const Vec3f p = 2.0f * Vec3f(box(rng), box(rng), box(rng));
    const TrianglePoint hit = closest_point_on_triangle(p, a, b, c);
    const double exact = std::sqrt(hit.distance_squared);
    const double sampled = sampled_distance(p, a, b, c, 200);
    const double step = 2.0 * std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()}) / 200;
    EXPECT_LE(exact, sampled + 1e-6);
    EXPECT_GE(exact, sampled - step);
    EXPECT_GE(hit.u, 0.0f);
    EXPECT_GE(hit.v, 0.0f);
    EXPECT_LE(hit.u + hit.v, 1.0f + 1e-6f);
    EXPECT_LT((a + hit.u * (b - a) + hit.v * (c - a) - hit.point).norm(), 1e-5f);
  }
}

TEST(TriangleDistance, DegenerateTrianglesUseTheirEdges) {
  // Collinear: the "triangle" is the segment from (0,0,0) to (2,0,0).
  const Vec3f a(0, 0, 0), b(1, 0, 0), c(2, 0, 0);
  TrianglePoint hit = closest_point_on_triangle(Vec3f(1.5f, 1, 0), a, b, c);
  EXPECT_NEAR(std::sqrt(hit.distance_squared), 1.0, 1e-6);
  EXPECT_NEAR(hit.point.x(), 1.5f, 1e-6f);
  hit = closest_point_on_triangle(Vec3f(3, 0, 0), a, b, c);
  EXPECT_NEAR(std::sqrt(hit.distance_squared), 1.0, 1e-6);
  // All three corners at one point.
  hit = closest_point_on_triangle(Vec3f(0, 3, 4), a, a, a);
  EXPECT_NEAR(std::sqrt(hit.distance_squared), 5.0, 1e-6);
  EXPECT_TRUE(std::isfinite(hit.u) && std::isfinite(hit.v));
}

TEST(TriangleDistance, VertexEdgeAndFaceRegions) {
  const Vec3f a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_NEAR(closest_point_on_triangle(Vec3f(0.2f, 0.2f, 0.5f), a, b, c).distance_squared, 0.25, 1e-7);  // face
  EXPECT_NEAR(closest_point_on_triangle(Vec3f(-1, -1, 0), a, b, c).distance_squared, 2.0, 1e-7);          // vertex a
  const TrianglePoint edge = closest_point_on_triangle(Vec3f(1, 1, 0), a, b, c);                          // edge bc
  EXPECT_NEAR(edge.distance_squared, 0.5, 1e-7);
  EXPECT_NEAR(edge.u, 0.5f, 1e-6f);
  EXPECT_NEAR(edge.v, 0.5f, 1e-6f);
}

}  // namespace
}  // namespace scanpaint::spatial
