#include "spatial/surface_query.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "support/test_meshes.h"

namespace scanpaint::spatial {
namespace {

// Independent of spatial/triangle_distance.h: project onto the plane, accept the projection when its
// barycentrics (solved by Cramer's rule) are inside, otherwise the nearest of the three edges.
double segment_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b) {
  const Vec3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double brute_triangle_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d e1 = b - a, e2 = c - a;
  const Vec3d n = e1.cross(e2);
  const double n2 = n.squaredNorm();
  if (n2 > 1e-20 * e1.squaredNorm() * e2.squaredNorm()) {
    const Vec3d q = p - n * (n.dot(p - a) / n2);
    const double d00 = e1.dot(e1), d01 = e1.dot(e2), d11 = e2.dot(e2);
    const double r0 = (q - a).dot(e1), r1 = (q - a).dot(e2);
    const double det = d00 * d11 - d01 * d01;
    const double u = (r0 * d11 - r1 * d01) / det;
    const double v = (d00 * r1 - d01 * r0) / det;
    if (u >= 0 && v >= 0 && u + v <= 1) return (q - p).norm();
  }
  return std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
}

double brute_closest_distance(const Mesh& mesh, const Vec3f& pf) {
  double best = std::numeric_limits<double>::infinity();
  const Vec3d p = pf.cast<double>();
  for (const Triangle& t : mesh.triangles) {
    best = std::min(best,
                    brute_triangle_distance(p, mesh.positions[t[0]].cast<double>(), mesh.positions[t[1]].cast<double>(),
                                            mesh.positions[t[2]].cast<double>()));
  }
  return best;
}

// Möller–Trumbore in double, over every triangle: the nearest t in [t_min, t_max] or nullopt.
std::optional<std::pair<double, std::uint32_t>> brute_ray(const Mesh& mesh, const Vec3d& o, const Vec3d& d,
                                                          double t_min, double t_max) {
  std::optional<std::pair<double, std::uint32_t>> best;
  for (std::uint32_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    const Vec3d a = mesh.positions[t[0]].cast<double>();
    const Vec3d e1 = mesh.positions[t[1]].cast<double>() - a;
    const Vec3d e2 = mesh.positions[t[2]].cast<double>() - a;
    const Vec3d pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-14) continue;
    const double inv = 1.0 / det;
    const Vec3d tv = o - a;
    const double u = tv.dot(pv) * inv;
    if (u < 0 || u > 1) continue;
    const Vec3d qv = tv.cross(e1);
    const double v = d.dot(qv) * inv;
    if (v < 0 || u + v > 1) continue;
    const double t_hit = e2.dot(qv) * inv;
    if (t_hit < t_min || t_hit > t_max) continue;
    if (!best || t_hit < best->first) best = std::make_pair(t_hit, f);
  }
  return best;
}

// A random triangle soup: overlapping, intersecting, some slivers and one degenerate triangle.
Mesh random_soup(std::mt19937& rng, int triangles) {
  std::uniform_real_distribution<float> box(-1.0f, 1.0f);
  std::uniform_real_distribution<float> size(0.05f, 0.4f);
  Mesh m;
  for (int i = 0; i < triangles; ++i) {
    const Vec3f centre(box(rng), box(rng), box(rng));
    const float s = size(rng);
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    for (int k = 0; k < 3; ++k) m.positions.push_back(centre + s * Vec3f(box(rng), box(rng), box(rng)));
    m.triangles.push_back({base, base + 1, base + 2});
  }
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  m.positions.push_back({0.1f, 0.1f, 0.1f});
  m.positions.push_back({0.3f, 0.3f, 0.3f});
  m.positions.push_back({0.5f, 0.5f, 0.5f});  // collinear: zero area
  m.triangles.push_back({base, base + 1, base + 2});
  return m;
}

Mesh load_glmark2_bunny() { return io::read_mesh(test::glmark2_bunny_path()); }

void expect_closest_matches_brute_force(const Mesh& mesh, const SurfaceQuery& query, const std::vector<Vec3f>& points,
                                        double scale) {
  for (const Vec3f& p : points) {
    const auto hit = query.closest_point(p);
    ASSERT_TRUE(hit.has_value());
    const double truth = brute_closest_distance(mesh, p);
    EXPECT_NEAR(hit->distance, truth, 1e-5 * scale) << "at " << p.transpose();
    EXPECT_NEAR((hit->point - p).norm(), hit->distance, 1e-5 * scale);
    // The returned point is the one its face and barycentrics describe.
    ASSERT_LT(hit->face, mesh.triangles.size());
    const Triangle& t = mesh.triangles[hit->face];
    const Vec3f from_bary =
        (1 - hit->u - hit->v) * mesh.positions[t[0]] + hit->u * mesh.positions[t[1]] + hit->v * mesh.positions[t[2]];
    EXPECT_LT((from_bary - hit->point).norm(), 1e-5 * scale);
    EXPECT_GE(hit->u, -1e-6f);
    EXPECT_GE(hit->v, -1e-6f);
    EXPECT_LE(hit->u + hit->v, 1.0f + 1e-6f);
  }
}

TEST(SurfaceQueryClosestPoint, MatchesBruteForceOnRandomSoup) {
  std::mt19937 rng(1);
  const Mesh mesh = random_soup(rng, 400);
  const SurfaceQuery query(mesh);
  std::uniform_real_distribution<float> box(-2.0f, 2.0f);
  std::vector<Vec3f> points;
  for (int i = 0; i < 2000; ++i) points.emplace_back(box(rng), box(rng), box(rng));
  expect_closest_matches_brute_force(mesh, query, points, 1.0);
}

TEST(SurfaceQueryClosestPoint, MatchesBruteForceOnBunnyNearAndFar) {
  const Mesh mesh = load_glmark2_bunny();
  ASSERT_GT(mesh.face_count(), 60000u);
  const SurfaceQuery query(mesh);
  const Aabb box = bounds(mesh);
  const float diagonal = box.diagonal();
  std::mt19937 rng(2);
  std::uniform_int_distribution<std::size_t> vertex(0, mesh.vertex_count() - 1);
  std::normal_distribution<float> jitter(0.0f, 0.02f * diagonal);
  std::uniform_real_distribution<float> far(-1.5f * diagonal, 1.5f * diagonal);
  std::vector<Vec3f> points;
  for (int i = 0; i < 150; ++i) {
    points.push_back(mesh.positions[vertex(rng)] + Vec3f(jitter(rng), jitter(rng), jitter(rng)));
  }
  for (int i = 0; i < 50; ++i) points.emplace_back(far(rng), far(rng), far(rng));
  expect_closest_matches_brute_force(mesh, query, points, diagonal);
}

TEST(SurfaceQueryClosestPoint, PointsOnTheSurfaceAreAtDistanceZero) {
  const Mesh mesh = test::icosphere(3);
  const SurfaceQuery query(mesh);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int i = 0; i < 200; ++i) {
    const std::uint32_t f = static_cast<std::uint32_t>(i * 7 % mesh.face_count());
    float u = unit(rng), v = unit(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const Triangle& t = mesh.triangles[f];
    const Vec3f p = (1 - u - v) * mesh.positions[t[0]] + u * mesh.positions[t[1]] + v * mesh.positions[t[2]];
    const auto hit = query.closest_point(p);
    ASSERT_TRUE(hit);
    EXPECT_LT(hit->distance, 1e-6f);
    EXPECT_LT((hit->point - p).norm(), 1e-6f);
  }
}

TEST(SurfaceQueryClosestPoint, MaxDistanceLimitsTheSearch) {
  const Mesh mesh = test::grid_plane(4, 4, 1.0f);
  const SurfaceQuery query(mesh);
  const Vec3f above(2.0f, 2.0f, 3.0f);
  EXPECT_FALSE(query.closest_point(above, 2.5f).has_value());
  const auto hit = query.closest_point(above, 3.5f);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 3.0f, 1e-6f);
  EXPECT_TRUE(query.closest_point(above, 3.0f).has_value()) << "max_distance is inclusive";
  EXPECT_FALSE(query.closest_point(above, -1.0f).has_value());
  // Beside the grid the closest point is on its boundary edge.
  const auto edge = query.closest_point(Vec3f(6.0f, 2.0f, 0.0f));
  ASSERT_TRUE(edge);
  EXPECT_NEAR(edge->distance, 2.0f, 1e-6f);
  EXPECT_NEAR(edge->point.x(), 4.0f, 1e-6f);
}

TEST(SurfaceQueryRay, MatchesBruteForceMollerTrumbore) {
  std::mt19937 rng(4);
  const Mesh mesh = random_soup(rng, 300);
  const SurfaceQuery query(mesh);
  std::uniform_real_distribution<float> box(-1.5f, 1.5f);
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3f origin(box(rng), box(rng), box(rng));
    const Vec3f target(box(rng), box(rng), box(rng));
    const Vec3f direction = 3.0f * (target - origin);  // not unit: intersect normalizes it
    const float t_min = i % 3 == 0 ? 0.2f : 0.0f;
    const float t_max = i % 5 == 0 ? 1.0f : std::numeric_limits<float>::infinity();
    const auto hit = query.intersect(origin, direction, t_min, t_max);
    const Vec3d d = direction.cast<double>().normalized();
    const auto truth = brute_ray(mesh, origin.cast<double>(), d, t_min, t_max);
    if (!truth) {
      // A grazing hit exactly at an edge may be found by one method only; then it must be right at t_min/t_max or
      // on an edge, which a 1e-4 widened brute force finds.
      if (hit) {
        const auto widened = brute_ray(mesh, origin.cast<double>(), d, t_min - 1e-4, t_max + 1e-4);
        EXPECT_TRUE(widened.has_value()) << "ray " << i << " hit face " << hit->face << " at t " << hit->t;
      }
      continue;
    }
    ++hits;
    ASSERT_TRUE(hit.has_value()) << "ray " << i << " missed; brute force t " << truth->first;
    EXPECT_NEAR(hit->t, truth->first, 1e-4) << "ray " << i;
    EXPECT_LT((hit->point - (origin + hit->t * d.cast<float>())).norm(), 1e-4f);
    if (hit->face != truth->second) {
      // Two faces at the same distance (the soup overlaps): both must be hit at that t.
      const auto& t = mesh.triangles[hit->face];
      EXPECT_NEAR(brute_triangle_distance(hit->point.cast<double>(), mesh.positions[t[0]].cast<double>(),
                                          mesh.positions[t[1]].cast<double>(), mesh.positions[t[2]].cast<double>()),
                  0.0, 1e-5);
    }
  }
  EXPECT_GT(hits, 500) << "the test should exercise many hits";
}

TEST(SurfaceQueryRay, HitsAPlaneAtTheExpectedDistance) {
  const Mesh mesh = test::grid_plane(10, 10, 0.1f);
  const SurfaceQuery query(mesh);
  const auto hit = query.intersect(Vec3f(0.55f, 0.45f, 2.0f), Vec3f(0, 0, -5.0f));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 2.0f, 1e-6f);
  EXPECT_NEAR(hit->point.z(), 0.0f, 1e-6f);
  EXPECT_NEAR(hit->point.x(), 0.55f, 1e-6f);
  EXPECT_FALSE(query.intersect(Vec3f(0.55f, 0.45f, 2.0f), Vec3f(0, 0, -1.0f), 0.0f, 1.9f));
  EXPECT_FALSE(query.intersect(Vec3f(0.55f, 0.45f, 2.0f), Vec3f(0, 0, 1.0f)));
  EXPECT_FALSE(query.intersect(Vec3f(3.0f, 0.45f, 2.0f), Vec3f(0, 0, -1.0f))) << "beside the grid";
}

TEST(SurfaceQueryOcclusion, ConstructedCases) {
  // A unit square wall in the plane x = 0, spanning y, z in [0, 1].
  Mesh wall;
  wall.positions = {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}};
  wall.triangles = {{0, 1, 2}, {0, 2, 3}};
  const SurfaceQuery query(wall);
  EXPECT_TRUE(query.occluded(Vec3f(-1, 0.5f, 0.5f), Vec3f(1, 0.5f, 0.5f), 1e-4f));
  EXPECT_FALSE(query.occluded(Vec3f(-1, 1.5f, 0.5f), Vec3f(1, 1.5f, 0.5f), 1e-4f)) << "passes beside the wall";
  EXPECT_FALSE(query.occluded(Vec3f(-1, 0.5f, 0.5f), Vec3f(-0.1f, 0.5f, 0.5f), 1e-4f)) << "stops short of it";
  // A point on the wall does not block itself within epsilon, in either direction.
  EXPECT_FALSE(query.occluded(Vec3f(0, 0.5f, 0.5f), Vec3f(1, 0.5f, 0.5f), 1e-4f));
  EXPECT_FALSE(query.occluded(Vec3f(-1, 0.5f, 0.5f), Vec3f(0, 0.5f, 0.5f), 1e-4f));
  EXPECT_FALSE(query.occluded(Vec3f(-1, 0.5f, 0.5f), Vec3f(-1, 0.5f, 0.5f), 1e-4f)) << "zero-length segment";
  // Through the shared diagonal edge: robust traversal must not let it slip between the two triangles.
  EXPECT_TRUE(query.occluded(Vec3f(-1, 0.5f, 0.5f), Vec3f(1, 0.5f, 0.5f), 0.0f));
  EXPECT_TRUE(query.occluded(Vec3f(-1, 0.25f, 0.25f), Vec3f(1, 0.25f, 0.25f), 0.0f));
}

TEST(SurfaceQueryOcclusion, ClosedSphereSeparatesInsideFromOutside) {
  const Mesh sphere = test::icosphere(3);
  const SurfaceQuery query(sphere);
  std::mt19937 rng(5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int i = 0; i < 200; ++i) {
    const Vec3f dir = Vec3f(normal(rng), normal(rng), normal(rng)).normalized();
    EXPECT_TRUE(query.occluded(Vec3f::Zero(), 3.0f * dir, 1e-4f));
    EXPECT_FALSE(query.occluded(Vec3f::Zero(), 0.5f * dir, 1e-4f));
    EXPECT_FALSE(query.occluded(2.0f * dir, 3.0f * dir, 1e-4f));
  }
  // Vertex to vertex: a chord stays inside the convex sphere, so only the end triangles are touched.
  EXPECT_FALSE(query.occluded(sphere.positions[0], sphere.positions[3], 1e-4f));
  // From outside, a vertex on the far side is hidden by the near side; one on the near side is seen.
  const Vec3f eye(0, 0, 5);
  EXPECT_TRUE(query.occluded(eye, Vec3f(0, 0, -1), 1e-4f));
  EXPECT_FALSE(query.occluded(eye, Vec3f(0, 0, 1), 1e-3f));
}

TEST(SurfaceQueryOcclusion, ManyMatchesOneByOne) {
  const Mesh mesh = load_glmark2_bunny();
  const SurfaceQuery query(mesh);
  const Aabb box = bounds(mesh);
  const Vec3f centre = 0.5f * (box.min + box.max);
  const Vec3f eye = centre + Vec3f(0, 0, 2.0f * box.diagonal());
  std::vector<Vec3f> targets(mesh.positions.begin(), mesh.positions.end());
  targets.push_back(eye);  // zero length: never blocked
  std::vector<std::uint8_t> blocked(targets.size(), 7);
  const float epsilon = 1e-4f * box.diagonal();
  query.occluded_many(eye, targets, epsilon, blocked);
  std::size_t visible = 0, hidden = 0;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    ASSERT_EQ(blocked[i] != 0, query.occluded(eye, targets[i], epsilon)) << "target " << i;
    (blocked[i] ? hidden : visible)++;
  }
  EXPECT_EQ(blocked.back(), 0);
  EXPECT_GT(visible, 5000u);
  EXPECT_GT(hidden, 5000u);
  std::vector<std::uint8_t> wrong_size(3);
  EXPECT_THROW(query.occluded_many(eye, targets, epsilon, wrong_size), InvalidInput);
}

TEST(SurfaceQueryUpdate, RefitFollowsMovedPositionsAndRebuildFollowsNewTriangles) {
  Mesh mesh = test::grid_plane(4, 4, 1.0f);
  SurfaceQuery query(mesh);
  const Vec3f p(2.0f, 2.0f, 3.0f);
  EXPECT_NEAR(query.closest_point(p)->distance, 3.0f, 1e-6f);
  for (Vec3f& v : mesh.positions) v.z() += 1.0f;
  query.refit();
  EXPECT_NEAR(query.closest_point(p)->distance, 2.0f, 1e-6f);
  EXPECT_NEAR(query.intersect(p, Vec3f(0, 0, -1))->t, 2.0f, 1e-6f);

  // A new triangle right under p, above the grid.
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  mesh.positions.push_back({1.5f, 1.5f, 2.5f});
  mesh.positions.push_back({2.5f, 1.5f, 2.5f});
  mesh.positions.push_back({2.0f, 2.5f, 2.5f});
  mesh.triangles.push_back({base, base + 1, base + 2});
  query.rebuild();
  const auto hit = query.closest_point(p);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->face, static_cast<std::uint32_t>(mesh.face_count() - 1));
  EXPECT_NEAR(hit->distance, 0.5f, 1e-6f);
  // refit() after a resize rebuilds instead of reading stale arrays.
  for (Vec3f& v : mesh.positions) v.z() -= 1.0f;
  mesh.positions.push_back({100, 100, 100});
  query.refit();
  EXPECT_NEAR(query.closest_point(p)->distance, 1.5f, 1e-6f);
}

// The local occlusion index against the whole mesh's index, every face held: in many small blocks, then with
// corners moved (refit), faces rewritten in place and faces appended (the fresh part, folded into blocks once
// it passes 512 faces). Each time, segment by segment, both answer the same.
TEST(LocalOcclusionIndex, AgreesWithTheWholeMeshIndexThroughMovesRewritesAndAppends) {
  Mesh mesh = test::icosphere(3);
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> bump(-0.08f, 0.08f), coordinate(-1.3f, 1.3f), unit(0.0f, 1.0f);
  for (Vec3f& p : mesh.positions) p *= 1.0f + bump(rng);
  LocalOcclusionIndex local;
  local.set_block_size(0.35f);
  std::vector<std::uint32_t> all(mesh.face_count());
  for (std::uint32_t f = 0; f < all.size(); ++f) all[f] = f;
  local.add_blocks(mesh, all);
  local.add_blocks(mesh, all);  // already held: nothing happens
  EXPECT_EQ(local.size(), mesh.face_count());
  EXPECT_GT(local.block_count(), 8u);
  EXPECT_EQ(local.take_built_faces(), mesh.face_count());
  Aabb everywhere;
  everywhere.extend(Vec3f::Constant(-2.0f));
  everywhere.extend(Vec3f::Constant(2.0f));
  const auto compare = [&](const char* stage) {
    local.commit(mesh);
    local.focus(everywhere);
    const SurfaceQuery whole(mesh);
    std::size_t blocked = 0, open = 0;
    for (int i = 0; i < 4000; ++i) {
      Vec3f a, b;
      if (i % 2 == 0) {
        a = Vec3f(coordinate(rng), coordinate(rng), coordinate(rng));
        b = Vec3f(coordinate(rng), coordinate(rng), coordinate(rng));
      } else {
        // From a vertex along the surface to another one nearby: grazing segments through shared edges.
        const auto v = static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.vertex_count() - 1));
        const auto w = static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.vertex_count() - 1));
        a = mesh.positions[v] * 1.02f;
        b = mesh.positions[v] + 0.3f * (mesh.positions[w] - mesh.positions[v]);
      }
      const bool expected = whole.occluded(a, b, 0.01f);
      ASSERT_EQ(local.occluded(a, b, 0.01f), expected) << stage << ", segment " << i;
      (expected ? blocked : open) += 1;
    }
    EXPECT_GT(blocked, 500u) << stage;
    EXPECT_GT(open, 500u) << stage;
  };
  compare("built");

  // Corners moved: the faces of 300 vertices take their new triangles.
  std::vector<std::vector<std::uint32_t>> faces_of(mesh.vertex_count());
  for (std::uint32_t f = 0; f < mesh.face_count(); ++f)
    for (const std::uint32_t v : mesh.triangles[f]) faces_of[v].push_back(f);
  std::vector<std::uint32_t> changed;
  for (int i = 0; i < 300; ++i) {
    const auto v = static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.vertex_count() - 1));
    mesh.positions[v] += Vec3f(bump(rng), bump(rng), bump(rng));
    changed.insert(changed.end(), faces_of[v].begin(), faces_of[v].end());
  }
  local.update(mesh, changed);
  EXPECT_EQ(local.take_built_faces(), 0u);  // a refit, no build
  compare("moved");

  // Faces split: (a, b, c) becomes (a, m, c) in place and (m, b, c) appended, m a little off the edge's middle.
  for (int round = 0; round < 3; ++round) {
    std::vector<std::uint32_t> rewritten, appended;
    for (int i = 0; i < 250; ++i) {
      const auto f = static_cast<std::uint32_t>(unit(rng) * static_cast<float>(mesh.face_count() - 1));
      const Triangle t = mesh.triangles[f];
      const auto m = static_cast<std::uint32_t>(mesh.vertex_count());
      mesh.positions.push_back(0.5f * (mesh.positions[t[0]] + mesh.positions[t[1]]) +
                               Vec3f(bump(rng), bump(rng), bump(rng)) * 0.2f);
      mesh.triangles[f] = Triangle{t[0], m, t[2]};
      mesh.triangles.push_back(Triangle{m, t[1], t[2]});
      rewritten.push_back(f);
      appended.push_back(static_cast<std::uint32_t>(mesh.face_count() - 1));
    }
    local.update(mesh, rewritten);
    local.add_fresh(appended);
    EXPECT_EQ(local.size(), mesh.face_count());
    compare(round == 0 ? "split once" : "split again");
  }

  // Blocks wholly outside a box go; every face meeting the box stays held.
  Aabb half;
  half.extend(Vec3f(0.2f, -2.0f, -2.0f));
  half.extend(Vec3f(2.0f, 2.0f, 2.0f));
  const std::size_t before = local.size();
  local.drop_outside(half);
  EXPECT_LT(local.size(), before);
  for (std::uint32_t f = 0; f < mesh.face_count(); ++f) {
    Aabb box;
    for (const std::uint32_t v : mesh.triangles[f]) box.extend(mesh.positions[v]);
    if (box.max.x() >= 0.2f) {
      ASSERT_TRUE(local.holds(f)) << f;
    }
  }

  // Refusals: an index out of range leaves the index as it was; a query before commit and focus.
  const std::uint32_t missing[] = {static_cast<std::uint32_t>(mesh.face_count() + 5)};
  EXPECT_THROW(local.add_blocks(mesh, missing), InvalidInput);
  EXPECT_LT(local.size(), before);
  EXPECT_THROW(local.set_block_size(0.0f), InvalidInput);
  local.commit(mesh);
  local.focus(everywhere);
  std::uint32_t held = 0;
  while (!local.holds(held)) ++held;
  const std::uint32_t one[] = {held};
  mesh.positions[mesh.triangles[held][0]].x() += 0.01f;
  local.update(mesh, one);
  EXPECT_THROW((void)local.occluded(Vec3f::Zero(), Vec3f::Ones(), 0.0f), std::logic_error);
  local.clear();
  EXPECT_EQ(local.size(), 0u);
  EXPECT_FALSE(local.holds(0));
}

// occluded_batch traces the segments in packets of 16, block by block: each answer must be occluded()'s, one
// ray at a time (and the whole mesh's index, the independent truth). Segments as the displacement brush casts
// them (from a tip to every vertex around it: coherent packets, a third of them blocked by the far side), through
// vertices and edges exactly (watertightness at shared edges), and random ones; after corners moved and faces
// split into the fresh part; with a packet's last lanes unused (counts not a multiple of 16).
TEST(LocalOcclusionIndex, BatchEqualsOneRayAtATimeThroughMovesAndSplits) {
  Mesh mesh = test::icosphere(3);
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> bump(-0.08f, 0.08f), coordinate(-1.3f, 1.3f), unit(0.0f, 1.0f);
  for (Vec3f& p : mesh.positions) p *= 1.0f + bump(rng);
  LocalOcclusionIndex local;
  local.set_block_size(0.4f);
  std::vector<std::uint32_t> all(mesh.face_count());
  for (std::uint32_t f = 0; f < all.size(); ++f) all[f] = f;
  local.add_blocks(mesh, all);
  Aabb everywhere;
  everywhere.extend(Vec3f::Constant(-2.0f));
  everywhere.extend(Vec3f::Constant(2.0f));
  std::vector<std::uint8_t> blocked;
  std::size_t total_blocked = 0, total_open = 0;
  const auto compare = [&](const char* stage, std::size_t count) {
    local.commit(mesh);
    local.focus(everywhere);
    const SurfaceQuery whole(mesh);
    std::vector<std::pair<Vec3f, Vec3f>> segments;
    // From a point outside the sphere to every vertex within reach of it (as a brush tip).
    const Vec3f tip = 1.4f * mesh.positions[static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.vertex_count() - 1))];
    for (const Vec3f& p : mesh.positions)
      if ((p - tip).norm() < 1.6f) segments.push_back({tip, p});
    // Through a vertex and through the middle of an edge, on to the far side (the segment crosses them inside).
    for (std::size_t i = 0; i < 200; ++i) {
      const Triangle& t = mesh.triangles[static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.face_count() - 1))];
      const Vec3f through = i % 2 == 0 ? mesh.positions[t[0]] : 0.5f * (mesh.positions[t[0]] + mesh.positions[t[1]]);
      segments.push_back({tip, tip + 1.5f * (through - tip)});
    }
    while (segments.size() < count)
      segments.push_back({Vec3f(coordinate(rng), coordinate(rng), coordinate(rng)),
                          Vec3f(coordinate(rng), coordinate(rng), coordinate(rng))});
    segments.resize(count);
    segments.push_back({tip, tip + Vec3f::Constant(0.001f)});  // shorter than both ends' epsilon: open
    local.begin_batch();
    for (const auto& [a, b] : segments) local.add_segment(a, b);
    ASSERT_EQ(local.batch_size(), segments.size());
    blocked.assign(segments.size(), 7);
    local.occluded_batch(0.01f, blocked);
    std::size_t stage_blocked = 0;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const bool one = local.occluded(segments[i].first, segments[i].second, 0.01f);
      ASSERT_EQ(whole.occluded(segments[i].first, segments[i].second, 0.01f), one) << stage << ", segment " << i;
      ASSERT_EQ(blocked[i], one ? 1 : 0) << stage << ", segment " << i;
      stage_blocked += one;
    }
    EXPECT_GT(stage_blocked, segments.size() / 10) << stage;
    EXPECT_LT(stage_blocked, segments.size() - segments.size() / 10) << stage;
    total_blocked += stage_blocked;
    total_open += segments.size() - stage_blocked;
  };
  compare("built", 1003);

  std::vector<std::vector<std::uint32_t>> faces_of(mesh.vertex_count());
  for (std::uint32_t f = 0; f < mesh.face_count(); ++f)
    for (const std::uint32_t v : mesh.triangles[f]) faces_of[v].push_back(f);
  std::vector<std::uint32_t> changed;
  for (int i = 0; i < 300; ++i) {
    const auto v = static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.vertex_count() - 1));
    mesh.positions[v] += Vec3f(bump(rng), bump(rng), bump(rng));
    changed.insert(changed.end(), faces_of[v].begin(), faces_of[v].end());
  }
  local.update(mesh, changed);
  compare("moved", 1500);

  std::vector<std::uint32_t> rewritten, appended;
  for (int i = 0; i < 300; ++i) {
    const auto f = static_cast<std::uint32_t>(unit(rng) * static_cast<float>(mesh.face_count() - 1));
    const Triangle t = mesh.triangles[f];
    const auto m = static_cast<std::uint32_t>(mesh.vertex_count());
    mesh.positions.push_back(0.5f * (mesh.positions[t[0]] + mesh.positions[t[1]]) +
                             Vec3f(bump(rng), bump(rng), bump(rng)) * 0.2f);
    mesh.triangles[f] = Triangle{t[0], m, t[2]};
    mesh.triangles.push_back(Triangle{m, t[1], t[2]});
    rewritten.push_back(f);
    appended.push_back(static_cast<std::uint32_t>(mesh.face_count() - 1));
  }
  local.update(mesh, rewritten);
  local.add_fresh(appended);  // under the fold: the fresh part answers too
  compare("split", 1201);
  EXPECT_GT(total_blocked, 300u);
  EXPECT_GT(total_open, 300u);

  // An empty batch; outputs that do not match the batch; a query before commit and focus.
  local.begin_batch();
  std::vector<std::uint8_t> none;
  EXPECT_NO_THROW(local.occluded_batch(0.01f, none));
  local.add_segment(Vec3f::Zero(), Vec3f::Ones());
  EXPECT_THROW(local.occluded_batch(0.01f, none), InvalidInput);
  std::vector<std::uint8_t> one(1);
  EXPECT_THROW(local.occluded_batch(-1.0f, one), InvalidInput);
  local.begin_batch();
  local.add_segment(Vec3f(std::numeric_limits<float>::quiet_NaN(), 0, 0), Vec3f::Ones());
  EXPECT_THROW(local.occluded_batch(0.01f, one), InvalidInput);
  local.update(mesh, rewritten);
  local.begin_batch();
  local.add_segment(Vec3f::Zero(), Vec3f::Ones());
  EXPECT_THROW(local.occluded_batch(0.01f, one), std::logic_error);
}

// select() narrows the blocks a run of segments may meet; occluded() through that choice must answer as occluded()
// over every focused block (and so as the whole mesh's index) for each segment inside the run's box: runs of
// segments from one tip to the vertices of a patch (as the displacement brush casts them) and random short ones.
TEST(LocalOcclusionIndex, SelectedBlocksAnswerAsEveryFocusedBlock) {
  Mesh mesh = test::icosphere(3);
  std::mt19937 rng(29);
  std::uniform_real_distribution<float> bump(-0.1f, 0.1f), unit(0.0f, 1.0f);
  for (Vec3f& p : mesh.positions) p *= 1.0f + bump(rng);
  LocalOcclusionIndex local;
  local.set_block_size(0.3f);
  std::vector<std::uint32_t> all(mesh.face_count());
  for (std::uint32_t f = 0; f < all.size(); ++f) all[f] = f;
  local.add_blocks(mesh, all);
  local.commit(mesh);
  Aabb everywhere;
  everywhere.extend(Vec3f::Constant(-2.0f));
  everywhere.extend(Vec3f::Constant(2.0f));
  local.focus(everywhere);
  const SurfaceQuery whole(mesh);
  ASSERT_GT(local.focused_blocks(), 20u);
  std::vector<std::uint32_t> blocks(local.focused_blocks());
  std::size_t blocked = 0, open = 0, chosen_total = 0, runs = 0;
  for (int run = 0; run < 300; ++run) {
    std::vector<std::pair<Vec3f, Vec3f>> segments;
    const auto v = static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.vertex_count() - 1));
    const Vec3f tip = mesh.positions[v] * (run % 3 == 0 ? 0.9f : 1.15f);  // inside (many blocked) or above
    for (int i = 0; i < 32; ++i) {
      const auto w = static_cast<std::size_t>(unit(rng) * static_cast<float>(mesh.vertex_count() - 1));
      const Vec3f target = i % 4 == 0 ? Vec3f(tip + Vec3f(bump(rng), bump(rng), bump(rng)))
                                      : Vec3f(mesh.positions[v] + 0.4f * (mesh.positions[w] - mesh.positions[v]));
      segments.emplace_back(tip, target);
    }
    Aabb box;
    for (const auto& [a, b] : segments) {
      box.extend(a);
      box.extend(b);
    }
    const std::size_t count = local.select(box, blocks);
    ASSERT_LE(count, local.focused_blocks());
    const std::span<const std::uint32_t> chosen(blocks.data(), count);
    chosen_total += count;
    ++runs;
    for (const auto& [a, b] : segments) {
      const bool expected = whole.occluded(a, b, 0.01f);
      ASSERT_EQ(local.occluded(a, b, 0.01f), expected) << "run " << run;
      ASSERT_EQ(local.occluded(a, b, 0.01f, chosen), expected) << "run " << run;
      (expected ? blocked : open) += 1;
    }
  }
  EXPECT_GT(blocked, 1000u);
  EXPECT_GT(open, 1000u);
  // The point of it: a run visits far fewer blocks than the sample focused.
  EXPECT_LT(static_cast<double>(chosen_total) / static_cast<double>(runs), 0.6 * static_cast<double>(local.focused_blocks()));
  // Refusals: too little room, a block index that is not focused.
  std::vector<std::uint32_t> small(1);
  EXPECT_THROW((void)local.select(everywhere, small), InvalidInput);
  const std::uint32_t missing[] = {static_cast<std::uint32_t>(local.focused_blocks())};
  EXPECT_THROW((void)local.occluded(Vec3f::Zero(), Vec3f::Ones(), 0.01f, missing), InvalidInput);
}

// The index's Embree objects must not limit the process's TBB parallelism. Its blocks once lived on a device made
// with "threads=1", which (Embree's TBB tasking) sets a process-wide tbb::global_control of one thread whenever no
// other Embree device is alive: with no SurfaceQuery around, every parallel loop of the program ran on one thread.
TEST(LocalOcclusionIndex, LeavesTheProcessParallelismAlone) {
  const auto hardware = static_cast<std::size_t>(tbb::info::default_concurrency());
  if (hardware < 2) GTEST_SKIP() << "one hardware thread: nothing to limit";
  const auto allowed = [] { return tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism); };
  const Mesh mesh = test::icosphere(2);
  std::vector<std::uint32_t> all(mesh.face_count());
  for (std::uint32_t f = 0; f < all.size(); ++f) all[f] = f;
  Aabb everywhere;
  everywhere.extend(Vec3f::Constant(-2.0f));
  everywhere.extend(Vec3f::Constant(2.0f));
  {
    LocalOcclusionIndex local;
    local.set_block_size(0.5f);
    local.add_blocks(mesh, all);
    local.commit(mesh);
    local.focus(everywhere);
    EXPECT_TRUE(local.occluded(Vec3f(0, 0, -2), Vec3f(0, 0, 2), 0.0f));
    EXPECT_GE(allowed(), hardware) << "a local index alone";
    { const SurfaceQuery whole(mesh); }
    EXPECT_GE(allowed(), hardware) << "after a SurfaceQuery came and went";
  }
  EXPECT_GE(allowed(), hardware) << "after the index is gone";
}

TEST(SurfaceQueryErrors, EmptyMeshesAndBadInput) {
  Mesh empty;
  empty.positions = {{0, 0, 0}};
  const SurfaceQuery none(empty);
  EXPECT_FALSE(none.closest_point(Vec3f(1, 2, 3)));
  EXPECT_FALSE(none.intersect(Vec3f(1, 2, 3), Vec3f(0, 0, 1)));
  EXPECT_FALSE(none.occluded(Vec3f(1, 2, 3), Vec3f(0, 0, 1), 0.0f));

  Mesh bad_index = test::tetrahedron();
  bad_index.triangles[2][1] = 17;
  EXPECT_THROW(SurfaceQuery{bad_index}, InvalidInput);
  Mesh bad_position = test::tetrahedron();
  bad_position.positions[1].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(SurfaceQuery{bad_position}, InvalidInput);

  const Mesh tet = test::tetrahedron();
  const SurfaceQuery query(tet);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(query.closest_point(Vec3f(nan, 0, 0)), InvalidInput);
  EXPECT_THROW(query.closest_point(Vec3f(0, 0, 0), nan), InvalidInput);
  EXPECT_THROW(query.intersect(Vec3f(0, 0, 0), Vec3f::Zero()), InvalidInput);
  EXPECT_THROW(query.intersect(Vec3f(0, 0, 0), Vec3f(1, 0, 0), -1.0f), InvalidInput);
  EXPECT_THROW(query.occluded(Vec3f(0, 0, 0), Vec3f(1, 0, 0), -1.0f), InvalidInput);
}

TEST(SurfaceQueryThreads, ConcurrentQueriesAgreeWithSequentialOnes) {
  const Mesh mesh = test::icosphere(4);
  const SurfaceQuery query(mesh);
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> box(-2.0f, 2.0f);
  std::vector<Vec3f> points(4000);
  for (Vec3f& p : points) p = Vec3f(box(rng), box(rng), box(rng));
  std::vector<float> sequential(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) sequential[i] = query.closest_point(points[i])->distance;
  std::vector<float> parallel(points.size());
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (std::size_t i = static_cast<std::size_t>(k); i < points.size(); i += 4) {
        parallel[i] = query.closest_point(points[i])->distance;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(sequential, parallel);
}

}  // namespace
}  // namespace scanpaint::spatial
