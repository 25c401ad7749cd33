#pragma once
// The closest point on one triangle to a query point, by the Voronoi regions of its vertices, edges and face.
// Degenerate triangles (zero area) fall back to the closest of their three edges, so the result is always a
// point of the (possibly flat) triangle. Computed in double so nearly degenerate slivers stay exact enough.

#include <algorithm>

#include "core/mesh.h"

namespace scanpaint::spatial {

struct TrianglePoint {
  Vec3f point;         //!< closest point, = a + u (b - a) + v (c - a)
  float u = 0, v = 0;  //!< barycentric weights of b and c
  double distance_squared = 0;
};

namespace detail {

inline void closest_on_segment(const Vec3d& p, const Vec3d& a, const Vec3d& b, double& t, double& d2) {
  const Vec3d ab = b - a;
  const double len2 = ab.squaredNorm();
  t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  d2 = (a + t * ab - p).squaredNorm();
}

}  // namespace detail

inline TrianglePoint closest_point_on_triangle(const Vec3f& pf, const Vec3f& af, const Vec3f& bf, const Vec3f& cf) {
  const Vec3d p = pf.cast<double>(), a = af.cast<double>(), b = bf.cast<double>(), c = cf.cast<double>();
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  double u = 0, v = 0;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  const Vec3d bp = p - b, cp = p - c;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  const double vc = d1 * d4 - d3 * d2;
  const double vb = d5 * d2 - d1 * d6;
  const double va = d3 * d6 - d5 * d4;
  const double area2 = ab.cross(ac).squaredNorm();
  // Zero-area (or sliver) triangles make the region tests ill-conditioned: take the best of the three edges.
  if (!(area2 > 1e-12 * ab.squaredNorm() * ac.squaredNorm())) {
    double t_ab, e_ab, t_ac, e_ac, t_bc, e_bc;
    detail::closest_on_segment(p, a, b, t_ab, e_ab);
    detail::closest_on_segment(p, a, c, t_ac, e_ac);
    detail::closest_on_segment(p, b, c, t_bc, e_bc);
    if (e_ab <= e_ac && e_ab <= e_bc) {
      u = t_ab;
    } else if (e_ac <= e_bc) {
      v = t_ac;
    } else {
      u = 1.0 - t_bc;
      v = t_bc;
    }
  } else if (d1 <= 0 && d2 <= 0) {
    // vertex a
  } else if (d3 >= 0 && d4 <= d3) {
    u = 1;
  } else if (d6 >= 0 && d5 <= d6) {
    v = 1;
  } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    u = d1 / (d1 - d3);
  } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    v = d2 / (d2 - d6);
  } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    v = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    u = 1.0 - v;
  } else {
    const double denom = 1.0 / (va + vb + vc);
    u = vb * denom;
    v = vc * denom;
  }
  const Vec3d q = a + u * ab + v * ac;
  TrianglePoint out;
  out.point = q.cast<float>();
  out.u = static_cast<float>(u);
  out.v = static_cast<float>(v);
  out.distance_squared = (q - p).squaredNorm();
  return out;
}

}  // namespace scanpaint::spatial
