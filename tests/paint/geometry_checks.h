#pragma once
// Brute-force checks for the geometry-editing brushes: bitwise mesh equality, edge lengths, angles, and the
// canvas's incremental index against one rebuilt from scratch.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "core/editable_topology.h"
#include "core/mesh.h"
#include "core/topology.h"
#include "core/voxel_hash.h"
#include "paint/canvas.h"
#include "spatial/surface_query.h"

namespace scanpaint::paint::test {

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

inline void expect_bitwise_equal(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.vertex_count(), b.vertex_count());
  EXPECT_EQ(a.face_count(), b.face_count());
  EXPECT_TRUE(same_bytes(a.positions, b.positions)) << "positions differ";
  EXPECT_TRUE(same_bytes(a.normals, b.normals)) << "normals differ";
  EXPECT_TRUE(same_bytes(a.colors, b.colors)) << "colours differ";
  EXPECT_TRUE(same_bytes(a.materials, b.materials)) << "materials differ";
  EXPECT_TRUE(a.triangles == b.triangles) << "triangles differ";
}

inline double longest_edge(const Mesh& m) {
  double longest = 0;
  for (const Triangle& t : m.triangles)
    for (int k = 0; k < 3; ++k)
      longest = std::max(longest, (m.positions[t[k]] - m.positions[t[(k + 1) % 3]]).cast<double>().norm());
  return longest;
}

//! The smallest interior angle of any triangle, degrees.
inline double min_angle_deg(const Mesh& m) {
  double smallest = 180;
  for (const Triangle& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = m.positions[t[k]].cast<double>();
      const Eigen::Vector3d u = m.positions[t[(k + 1) % 3]].cast<double>() - p;
      const Eigen::Vector3d w = m.positions[t[(k + 2) % 3]].cast<double>() - p;
      const double angle = std::atan2(u.cross(w).norm(), u.dot(w)) * 180.0 / 3.14159265358979323846;
      smallest = std::min(smallest, angle);
    }
  return smallest;
}

//! The canvas's topology, voxel hash and ray index answer as ones built from scratch on its mesh.
inline void expect_index_matches_rebuilt(Canvas& canvas, std::uint32_t seed, bool check_rays) {
  const Mesh& mesh = canvas.mesh();
  const Topology fresh = build_topology(mesh);
  const EditableTopology& topology = canvas.topology();
  ASSERT_EQ(topology.vertex_count(), mesh.vertex_count());
  std::size_t bad_rows = 0;
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    const auto a = topology.faces(v), b = fresh.vertex_faces.row(v);
    const auto c = topology.neighbours(v), d = fresh.vertex_vertices.row(v);
    if (!std::equal(a.begin(), a.end(), b.begin(), b.end()) || !std::equal(c.begin(), c.end(), d.begin(), d.end()))
      ++bad_rows;
  }
  EXPECT_EQ(bad_rows, 0u) << "adjacency rows differ from a rebuilt topology";

  const Aabb box = bounds(mesh);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const auto random_point = [&] {
    return Vec3f(box.min + box.extent().cwiseProduct(Vec3f(unit(rng), unit(rng), unit(rng))));
  };
  const float diagonal = box.diagonal();
  for (int q = 0; q < 200; ++q) {
    const Vec3f c = random_point();
    const float r = diagonal * (0.02f + 0.2f * unit(rng));
    std::vector<std::uint32_t> got;
    canvas.voxel_hash().query_radius(c, r, got);
    std::sort(got.begin(), got.end());
    std::vector<std::uint32_t> want;
    for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
      if ((mesh.positions[v] - c).squaredNorm() <= r * r) want.push_back(v);
    ASSERT_EQ(got, want) << "radius query " << q;
  }

  if (!check_rays) return;
  const spatial::SurfaceQuery* incremental = canvas.ray_index();
  ASSERT_NE(incremental, nullptr);
  const spatial::SurfaceQuery rebuilt(mesh);
  for (int q = 0; q < 300; ++q) {
    const Vec3f origin = random_point() + Vec3f::Constant(0.5f * diagonal) * (unit(rng) - 0.5f);
    const Vec3f target = random_point();
    const Vec3f direction = target - origin;
    if (direction.norm() < 1e-6f) continue;
    const auto a = incremental->intersect(origin, direction), b = rebuilt.intersect(origin, direction);
    ASSERT_EQ(a.has_value(), b.has_value()) << "ray " << q;
    if (a) {
      EXPECT_NEAR(a->t, b->t, 1e-5f * diagonal) << "ray " << q;
      EXPECT_EQ(a->face, b->face) << "ray " << q;
    }
    EXPECT_EQ(incremental->occluded(origin, target, 0.0f), rebuilt.occluded(origin, target, 0.0f)) << "ray " << q;
    const auto ca = incremental->closest_point(origin), cb = rebuilt.closest_point(origin);
    ASSERT_EQ(ca.has_value(), cb.has_value());
    if (ca) {
      EXPECT_NEAR(ca->distance, cb->distance, 1e-5f * diagonal) << "closest point " << q;
    }
  }
}

}  // namespace scanpaint::paint::test
