#include "registration/point_index.h"

#include <gtest/gtest.h>

#include <random>

#include "core/sampling.h"
#include "registration/icp.h"
#include "spatial/triangle_distance.h"
#include "support/test_meshes.h"

namespace scanpaint::registration {
namespace {

// Against brute force, on clustered, duplicated and flat point sets.
TEST(PointIndex, NearestMatchesBruteForce) {
  std::mt19937 rng(4);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (const int kind : {0, 1, 2}) {
    std::vector<Vec3f> points;
    for (int i = 0; i < 3000; ++i) {
      Vec3f p(normal(rng), normal(rng), normal(rng));
      if (kind == 1) p = Vec3f(std::round(p.x()), std::round(p.y()), 0.0f);  // many duplicates, all in a plane
      if (kind == 2) p.x() *= 100.0f;                                         // elongated
      points.push_back(p);
    }
    const PointIndex index(points);
    ASSERT_EQ(index.size(), points.size());
    for (int q = 0; q < 500; ++q) {
      const Vec3f p(3 * normal(rng), 3 * normal(rng), 3 * normal(rng));
      float best = std::numeric_limits<float>::infinity();
      for (const Vec3f& x : points) best = std::min(best, (x - p).squaredNorm());
      const PointIndex::Nearest n = index.nearest(p);
      EXPECT_EQ(n.distance_squared, best) << "kind " << kind << " query " << q;
      EXPECT_EQ((points[n.index] - p).squaredNorm(), n.distance_squared);
    }
  }
  const std::vector<Vec3f> one{Vec3f(1, 2, 3)};
  EXPECT_EQ(PointIndex(one).nearest(Vec3f(5, 5, 5)).index, 0u);
}

// The surface summary lies on the surface, has its fixed size whatever the mesh, and is spread by area:
// on a sphere each octant holds an eighth of it.
TEST(SurfaceSummary, FixedSizeOnTheSurfaceSpreadByArea) {
  for (const int levels : {1, 4}) {
    const Mesh sphere = test::icosphere(levels);
    const Registrar registrar(sphere);
    const auto points = registrar.summary_points();
    ASSERT_EQ(points.size(), Registrar::kSummaryPoints) << levels;
    ASSERT_EQ(registrar.summary_normals().size(), points.size());
    std::array<int, 8> octants{};
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto hit = registrar.surface().closest_point(points[i]);
      ASSERT_TRUE(hit);
      EXPECT_LT(hit->distance, 1e-5f);
      EXPECT_NEAR(registrar.summary_normals()[i].norm(), 1.0f, 1e-5f);
      ++octants[(points[i].x() > 0) | (points[i].y() > 0) << 1 | (points[i].z() > 0) << 2];
    }
    for (const int n : octants) EXPECT_NEAR(n, Registrar::kSummaryPoints / 8.0, 0.03 * Registrar::kSummaryPoints / 8.0);
  }
}

// On the summary, ICP from a nearby start gets within the summary's spacing of the truth, and its cost
// does not depend on the mesh (checked in bench/registration_bench.cpp, not here).
TEST(SurfaceSummary, IcpOnTheSummaryConverges) {
  Mesh lopsided = test::icosphere(4);
  for (Vec3f& p : lopsided.positions) p = Vec3f(1.6f * p.x(), 0.9f * p.y() + (p.x() > 0 ? 0.3f * p.x() : 0.0f), 0.6f * p.z());
  const Registrar registrar(lopsided);
  std::vector<Vec3d> samples;
  for (const SurfacePoint& p : sample_surface(lopsided, 500, 3)) samples.push_back(p.position);
  Similarity start;
  start.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Vec3d(1, 1, 0).normalized()));
  start.translation = Vec3d(0.05, -0.03, 0.02);
  IcpOptions options;
  options.estimate_scale = false;
  options.convergence.max_iterations = 60;
  const IcpResult r = registrar.icp_on_summary(samples, start, options);
  EXPECT_LT(r.mesh_from_tracker.rotation.angularDistance(Eigen::Quaterniond::Identity()), 0.01);
  EXPECT_LT(r.mesh_from_tracker.translation.norm(), 0.01);
  EXPECT_EQ(r.mesh_from_tracker.scale, 1.0);
}

}  // namespace
}  // namespace scanpaint::registration
