#pragma once
// Meshes for the paint tests (the paper's Fig. 5 geometries) and brute-force references that share no code
// with paint/.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::paint::test {

using Vec3d = Eigen::Vector3d;

inline Vec3d to_d(const Vec3f& v) { return v.cast<double>(); }

inline constexpr Rgba8 kWhite{255, 255, 255, 255};

//! A rotation drawn uniformly (a normalized 4-D Gaussian).
inline Eigen::Quaternionf random_orientation(std::mt19937& rng) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  Eigen::Quaternionf q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  return q;
}

//! The mean length of the triangles' edges (each edge once per triangle using it), in double.
inline double mean_edge_length(const Mesh& mesh) {
  double total = 0;
  std::size_t edges = 0;
  for (const Triangle& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      total += (to_d(mesh.positions[t[k]]) - to_d(mesh.positions[t[(k + 1) % 3]])).norm();
      ++edges;
    }
  return edges ? total / static_cast<double>(edges) : 0.0;
}

//! Distance from p to the segment [a, b] and the parameter of the closest point.
inline double segment_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, double* s_out = nullptr) {
  const Vec3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  if (s_out) *s_out = s;
  return (a + s * ab - p).norm();
}

//! Möller–Trumbore: the distance along the unit direction d from o at which the segment hits triangle
//! (a, b, c), or a negative number.
inline double ray_triangle(const Vec3d& o, const Vec3d& d, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d e1 = b - a, e2 = c - a;
  const Vec3d pv = d.cross(e2);
  const double det = e1.dot(pv);
  if (std::abs(det) < 1e-14) return -1;
  const double inv = 1.0 / det;
  const Vec3d tv = o - a;
  const double u = tv.dot(pv) * inv;
  if (u < 0 || u > 1) return -1;
  const Vec3d qv = tv.cross(e1);
  const double v = d.dot(qv) * inv;
  if (v < 0 || u + v > 1) return -1;
  return e2.dot(qv) * inv;
}

enum class Sight { clear, blocked, ambiguous };

//! Whether any triangle blocks the segment from `from` to `to`: blocked when a hit lies at least 2·eps from
//! both ends, clear when no hit lies within [eps/2, length - eps/2], ambiguous otherwise.
inline Sight brute_sight(const Mesh& mesh, const Vec3d& from, const Vec3d& to, double eps) {
  const Vec3d d = (to - from).normalized();
  const double length = (to - from).norm();
  bool near_hit = false;
  for (const Triangle& t : mesh.triangles) {
    const double h =
        ray_triangle(from, d, to_d(mesh.positions[t[0]]), to_d(mesh.positions[t[1]]), to_d(mesh.positions[t[2]]));
    if (h >= 2 * eps && h <= length - 2 * eps) return Sight::blocked;
    if (h >= 0.5 * eps && h <= length - 0.5 * eps) near_hit = true;
  }
  return near_hit ? Sight::ambiguous : Sight::clear;
}

//! A polyline profile in the xz-plane swept along y from -half_width to +half_width: quads split in two,
//! normals on the side the profile turns left of (for a profile running towards +x, +z).
inline Mesh extrude_profile(const std::vector<Eigen::Vector2f>& profile, float half_width, float spacing) {
  Mesh m;
  const int rows = std::max(1, static_cast<int>(std::lround(2 * half_width / spacing)));
  const auto columns = static_cast<std::uint32_t>(profile.size());
  for (int j = 0; j <= rows; ++j) {
    const float y = -half_width + 2 * half_width * static_cast<float>(j) / static_cast<float>(rows);
    for (const Eigen::Vector2f& q : profile) m.positions.push_back({q.x(), y, q.y()});
  }
  for (int j = 0; j < rows; ++j)
    for (std::uint32_t i = 0; i + 1 < columns; ++i) {
      const std::uint32_t a = static_cast<std::uint32_t>(j) * columns + i, b = a + 1, c = a + columns + 1,
                          d = a + columns;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  return m;
}

//! Appends points from a to b (excluding a) every `spacing` at most.
inline void append_line(std::vector<Eigen::Vector2f>& profile, const Eigen::Vector2f& b, float spacing) {
  const Eigen::Vector2f a = profile.back();
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
  for (int i = 1; i <= n; ++i) profile.push_back(a + (b - a) * (static_cast<float>(i) / static_cast<float>(n)));
}

//! Fig. 5A: a plane (z = 0, x in [-2, 2]) cut by a narrow indentation: walls at x = ±half_gap from z = 0 down
//! to z = -depth, and a floor between them.
inline Mesh indentation(float half_gap, float depth, float spacing) {
  std::vector<Eigen::Vector2f> profile{{-2.0f, 0.0f}};
  append_line(profile, {-half_gap, 0.0f}, spacing);
  append_line(profile, {-half_gap, -depth}, spacing);
  append_line(profile, {half_gap, -depth}, spacing);
  append_line(profile, {half_gap, 0.0f}, spacing);
  append_line(profile, {2.0f, 0.0f}, spacing);
  return extrude_profile(profile, 1.0f, spacing);
}

//! Fig. 5B: a height field with two peaks, A (height 2 at x = -1) and B (height 1.5 at x = +1), over
//! x in [-3, 3], y in [-1.5, 1.5].
inline float two_peaks_height(float x, float y) {
  return 2.0f * std::exp(-((x + 1) * (x + 1) + y * y) / 0.25f) + 1.5f * std::exp(-((x - 1) * (x - 1) + y * y) / 0.36f);
}

inline Mesh two_peaks(float spacing) {
  Mesh m;
  const int nx = static_cast<int>(std::lround(6.0f / spacing)), ny = static_cast<int>(std::lround(3.0f / spacing));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const float x = -3.0f + 6.0f * static_cast<float>(i) / static_cast<float>(nx);
      const float y = -1.5f + 3.0f * static_cast<float>(j) / static_cast<float>(ny);
      m.positions.push_back({x, y, two_peaks_height(x, y)});
    }
  const auto id = [nx](int i, int j) { return static_cast<std::uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

}  // namespace scanpaint::paint::test
