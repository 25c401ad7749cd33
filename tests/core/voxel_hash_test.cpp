#include "core/voxel_hash.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/errors.h"
#include "support/test_meshes.h"

namespace scanpaint {
namespace {

std::vector<Vec3f> random_points(std::size_t n, std::uint32_t seed, float extent) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  std::vector<Vec3f> p(n);
  for (auto& x : p) x = {u(rng), u(rng), u(rng)};
  return p;
}

std::vector<std::uint32_t> brute_radius(const std::vector<Vec3f>& p, const Vec3f& c, float r) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    if ((p[i] - c).squaredNorm() <= r * r) out.push_back(i);
  return out;
}

std::optional<std::uint32_t> brute_nearest(const std::vector<Vec3f>& p, const Vec3f& c) {
  std::optional<std::uint32_t> best;
  float best_d = std::numeric_limits<float>::infinity();
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    const float d = (p[i] - c).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

TEST(VoxelHash, RadiusQueriesMatchBruteForce) {
  const auto pts = random_points(20000, 1, 10.0f);
  const VoxelHash hash(pts, 0.7f);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-12.0f, 12.0f), ur(0.0f, 3.0f);
  for (int q = 0; q < 300; ++q) {
    const Vec3f c(u(rng), u(rng), u(rng));
    const float r = ur(rng);
    std::vector<std::uint32_t> got;
    hash.query_radius(c, r, got);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, brute_radius(pts, c, r)) << "query " << q;
  }
}

TEST(VoxelHash, BoxQueriesMatchBruteForce) {
  const auto pts = random_points(5000, 3, 5.0f);
  const VoxelHash hash(pts, 0.45f);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-6.0f, 6.0f);
  for (int q = 0; q < 200; ++q) {
    Aabb box;
    box.extend({u(rng), u(rng), u(rng)});
    box.extend({u(rng), u(rng), u(rng)});
    std::vector<std::uint32_t> got, want;
    hash.query_box(box, got);
    std::sort(got.begin(), got.end());
    for (std::uint32_t i = 0; i < pts.size(); ++i)
      if ((pts[i].array() >= box.min.array()).all() && (pts[i].array() <= box.max.array()).all()) want.push_back(i);
    EXPECT_EQ(got, want);
  }
}

TEST(VoxelHash, NearestMatchesBruteForceNearAndFar) {
  const auto pts = random_points(3000, 5, 4.0f);
  const VoxelHash hash(pts, 0.3f);
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> near(-5.0f, 5.0f), far(-200.0f, 200.0f);
  for (int q = 0; q < 300; ++q) {
    const Vec3f c = q % 3 == 0 ? Vec3f(far(rng), far(rng), far(rng)) : Vec3f(near(rng), near(rng), near(rng));
    const auto got = hash.nearest(c);
    const auto want = brute_nearest(pts, c);
    ASSERT_TRUE(got.has_value());
    EXPECT_FLOAT_EQ((pts[*got] - c).norm(), (pts[*want] - c).norm()) << "query " << q;
  }
}

TEST(VoxelHash, NearestRespectsMaxDistance) {
  const std::vector<Vec3f> pts = {{0, 0, 0}, {10, 0, 0}};
  const VoxelHash hash(pts, 1.0f);
  EXPECT_FALSE(hash.nearest({5, 5, 0}, 2.0f).has_value());
  EXPECT_EQ(hash.nearest({9, 0.5f, 0}, 2.0f), std::optional<std::uint32_t>(1));
}

TEST(VoxelHash, SurfacePointsInHollowSphere) {
  // Vertices on a sphere only; queries at the empty centre must still find the nearest one.
  Mesh sphere = test::icosphere(4);
  for (auto& p : sphere.positions) p *= 50.0f;
  const VoxelHash hash(sphere.positions, VoxelHash::suggest_voxel_size(sphere));
  for (const Vec3f& c : {Vec3f(0, 0, 0), Vec3f(3, -2, 1), Vec3f(0, 0, 49)}) {
    const auto got = hash.nearest(c);
    ASSERT_TRUE(got);
    EXPECT_FLOAT_EQ((sphere.positions[*got] - c).norm(), (sphere.positions[*brute_nearest(sphere.positions, c)] - c).norm());
  }
}

TEST(VoxelHash, MemoryGrowsWithOccupiedVoxelsOnly) {
  // The same points spread over a huge empty box cost no more than packed together.
  auto pts = random_points(1000, 7, 1.0f);
  const VoxelHash compact(pts, 0.5f);
  pts.push_back({1000, 1000, 1000});
  const VoxelHash spread(pts, 0.5f);
  EXPECT_EQ(spread.occupied_voxels(), compact.occupied_voxels() + 1);
  EXPECT_LT(spread.memory_bytes(), compact.memory_bytes() * 2 + 64);
  EXPECT_LE(compact.occupied_voxels(), 64u);  // (2 / 0.5)^3 voxels at most
}

TEST(VoxelHash, IncrementalUpdatesMatchRebuild) {
  auto pts = random_points(4000, 8, 3.0f);
  VoxelHash hash(pts, 0.4f);
  std::mt19937 rng(9);
  std::uniform_int_distribution<std::uint32_t> pick(0, 3999);
  std::normal_distribution<float> step(0.0f, 0.8f);
  for (int i = 0; i < 500; ++i) {
    const std::uint32_t v = pick(rng);
    const Vec3f old = pts[v];
    pts[v] += Vec3f(step(rng), step(rng), step(rng));
    hash.move_vertex(v, old);
  }
  pts.reserve(pts.size() + 100);
  for (int i = 0; i < 100; ++i) {
    pts.push_back(Vec3f(step(rng), step(rng), step(rng)) * 5.0f);
    hash.add_vertex(static_cast<std::uint32_t>(pts.size() - 1));
  }
  std::uniform_real_distribution<float> u(-6.0f, 6.0f);
  for (int q = 0; q < 200; ++q) {
    const Vec3f c(u(rng), u(rng), u(rng));
    std::vector<std::uint32_t> got;
    hash.query_radius(c, 1.5f, got);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, brute_radius(pts, c, 1.5f));
    const auto n = hash.nearest(c);
    ASSERT_TRUE(n);
    EXPECT_FLOAT_EQ((pts[*n] - c).norm(), (pts[*brute_nearest(pts, c)] - c).norm());
  }
}

TEST(VoxelHash, RejectsBadVoxelSize) {
  const std::vector<Vec3f> pts = {{0, 0, 0}};
  EXPECT_THROW(VoxelHash(pts, 0.0f), InvalidInput);
  EXPECT_THROW(VoxelHash(pts, -1.0f), InvalidInput);
  EXPECT_THROW(VoxelHash(pts, std::numeric_limits<float>::quiet_NaN()), InvalidInput);
  const std::vector<Vec3f> far = {{1e9f, 0, 0}};
  EXPECT_THROW(VoxelHash(far, 1e-3f), InvalidInput);
}

TEST(VoxelHash, EmptyHashAnswersNothing) {
  const std::vector<Vec3f> none;
  const VoxelHash hash(none, 1.0f);
  std::vector<std::uint32_t> out;
  hash.query_radius({0, 0, 0}, 10.0f, out);
  EXPECT_TRUE(out.empty());
  EXPECT_FALSE(hash.nearest({0, 0, 0}).has_value());
}

}  // namespace
}  // namespace scanpaint
