#include "atlas/flatten.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>

namespace scanpaint::atlas {
namespace {

using Vec2d = Eigen::Vector2d;

double cross2(const Vec2d& a, const Vec2d& b) { return a.x() * b.y() - a.y() * b.x(); }

Vec3d position(const Mesh& mesh, const ChartMesh& chart, std::uint32_t local) {
  return mesh.positions[chart.local_to_mesh[local]].cast<double>();
}

// The triangle in its own plane: q0 at the origin, q1 on +x, q2 above (counter-clockwise).
std::array<Vec2d, 3> local_frame(const Vec3d& q0, const Vec3d& q1, const Vec3d& q2) {
  const Vec3d e1 = q1 - q0, e2 = q2 - q0;
  const double l1 = e1.norm();
  const Vec3d x = e1 / l1;
  const Vec3d n = e1.cross(e2);
  const Vec3d y = n.normalized().cross(x);
  return {Vec2d(0, 0), Vec2d(l1, 0), Vec2d(e2.dot(x), e2.dot(y))};
}

// Whether two segments (p0, p1) and (q0, q1) that share no endpoint cross or touch.
bool segments_meet(const Vec2d& p0, const Vec2d& p1, const Vec2d& q0, const Vec2d& q1) {
  const double d1 = cross2(p1 - p0, q0 - p0), d2 = cross2(p1 - p0, q1 - p0);
  const double d3 = cross2(q1 - q0, p0 - q0), d4 = cross2(q1 - q0, p1 - q0);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on_segment = [](const Vec2d& a, const Vec2d& b, const Vec2d& c) {  // c on segment ab, given collinear
    return std::min(a.x(), b.x()) <= c.x() && c.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= c.y() &&
           c.y() <= std::max(a.y(), b.y());
  };
  return (d1 == 0 && on_segment(p0, p1, q0)) || (d2 == 0 && on_segment(p0, p1, q1)) ||
         (d3 == 0 && on_segment(q0, q1, p0)) || (d4 == 0 && on_segment(q0, q1, p1));
}

// Sweep over x: any two boundary edges that share no vertex and meet.
bool boundary_crosses(const ChartMesh& chart, const std::vector<Vec2d>& uv) {
  struct Segment {
    std::uint32_t a, b;
    double min_x, max_x;
  };
  std::vector<Segment> segments;
  for (std::size_t i = 0; i < chart.triangles.size(); ++i) {
    const Triangle& t = chart.triangles[i];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      // A boundary edge is one whose reverse no face of the chart has; count via the chart's sorted list below.
      segments.push_back({a, b, std::min(uv[a].x(), uv[b].x()), std::max(uv[a].x(), uv[b].x())});
    }
  }
  // Keep the edges that appear once (as an unordered pair): the boundary.
  std::sort(segments.begin(), segments.end(), [](const Segment& x, const Segment& y) {
    return std::minmax(x.a, x.b) < std::minmax(y.a, y.b);
  });
  std::vector<Segment> boundary;
  for (std::size_t i = 0; i < segments.size();) {
    std::size_t j = i + 1;
    while (j < segments.size() && std::minmax(segments[j].a, segments[j].b) == std::minmax(segments[i].a, segments[i].b))
      ++j;
    if (j - i == 1) boundary.push_back(segments[i]);
    i = j;
  }
  std::sort(boundary.begin(), boundary.end(), [](const Segment& x, const Segment& y) { return x.min_x < y.min_x; });
  for (std::size_t i = 0; i < boundary.size(); ++i)
    for (std::size_t j = i + 1; j < boundary.size() && boundary[j].min_x <= boundary[i].max_x; ++j) {
      const Segment& s = boundary[i];
      const Segment& r = boundary[j];
      if (s.a == r.a || s.a == r.b || s.b == r.a || s.b == r.b) continue;
      if (segments_meet(uv[s.a], uv[s.b], uv[r.a], uv[r.b])) return true;
    }
  return false;
}

// Fallback when the solve fails: orthogonal projection onto the plane of the area-weighted mean normal.
std::vector<Vec2d> project_to_plane(const Mesh& mesh, const ChartMesh& chart) {
  Vec3d n = Vec3d::Zero();
  for (const Triangle& t : chart.triangles)
    n += (position(mesh, chart, t[1]) - position(mesh, chart, t[0]))
             .cross(position(mesh, chart, t[2]) - position(mesh, chart, t[0]));
  if (n.squaredNorm() == 0) n = Vec3d::UnitZ();
  n.normalize();
  const Vec3d x = n.unitOrthogonal();
  const Vec3d y = n.cross(x);
  std::vector<Vec2d> uv(chart.local_to_mesh.size());
  for (std::uint32_t v = 0; v < uv.size(); ++v) {
    const Vec3d p = position(mesh, chart, v);
    uv[v] = {p.dot(x), p.dot(y)};
  }
  return uv;
}

bool lscm(const Mesh& mesh, const ChartMesh& chart, std::vector<Vec2d>& uv) {
  const std::size_t nv = chart.local_to_mesh.size();
  // Pins: a vertex farthest from vertex 0, then the vertex farthest from that one.
  auto farthest = [&](std::uint32_t from) {
    const Vec3d p = position(mesh, chart, from);
    std::uint32_t best = from;
    double best_d = -1;
    for (std::uint32_t v = 0; v < nv; ++v)
      if (const double d = (position(mesh, chart, v) - p).squaredNorm(); d > best_d) {
        best_d = d;
        best = v;
      }
    return best;
  };
  const std::uint32_t pin_a = farthest(0);
  const std::uint32_t pin_b = farthest(pin_a);
  if (pin_a == pin_b) return false;
  const double span = (position(mesh, chart, pin_b) - position(mesh, chart, pin_a)).norm();
  // Unknowns u_0..u_{n-1}, v_0..v_{n-1} without the pins' four.
  std::vector<std::int64_t> column(2 * nv);
  std::int64_t free = 0;
  for (std::size_t i = 0; i < 2 * nv; ++i) {
    const std::size_t v = i % nv;
    column[i] = (v == pin_a || v == pin_b) ? -1 : free++;
  }
  Eigen::VectorXd pinned = Eigen::VectorXd::Zero(2 * nv);
  pinned[pin_b] = span;  // u of pin_b; pin_a at the origin, both v = 0
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(12 * chart.triangles.size());
  std::vector<double> rhs_rows;
  rhs_rows.reserve(2 * chart.triangles.size());
  std::int64_t row = 0;
  for (const Triangle& t : chart.triangles) {
    const Vec3d q0 = position(mesh, chart, t[0]), q1 = position(mesh, chart, t[1]), q2 = position(mesh, chart, t[2]);
    const double area = 0.5 * (q1 - q0).cross(q2 - q0).norm();
    if (!(area > 0)) continue;
    const std::array<Vec2d, 3> p = local_frame(q0, q1, q2);
    // Gradient of corner j's hat function: the opposite edge turned a quarter, over twice the area.
    double gx[3], gy[3];
    for (int j = 0; j < 3; ++j) {
      const Vec2d e = p[(j + 2) % 3] - p[(j + 1) % 3];
      gx[j] = -e.y() / (2 * area);
      gy[j] = e.x() / (2 * area);
    }
    const double w = std::sqrt(area);
    // Cauchy-Riemann residuals: u_x - v_y and u_y + v_x, each weighted by sqrt(area).
    double rhs0 = 0, rhs1 = 0;
    for (int j = 0; j < 3; ++j) {
      const std::size_t u_index = t[j], v_index = nv + t[j];
      const double r0_u = w * gx[j], r0_v = -w * gy[j];
      const double r1_u = w * gy[j], r1_v = w * gx[j];
      if (column[u_index] >= 0) {
        entries.emplace_back(row, column[u_index], r0_u);
        entries.emplace_back(row + 1, column[u_index], r1_u);
      } else {
        rhs0 -= r0_u * pinned[u_index];
        rhs1 -= r1_u * pinned[u_index];
      }
      if (column[v_index] >= 0) {
        entries.emplace_back(row, column[v_index], r0_v);
        entries.emplace_back(row + 1, column[v_index], r1_v);
      } else {
        rhs0 -= r0_v * pinned[v_index];
        rhs1 -= r1_v * pinned[v_index];
      }
    }
    rhs_rows.push_back(rhs0);
    rhs_rows.push_back(rhs1);
    row += 2;
  }
  Eigen::SparseMatrix<double> a(row, free);
  a.setFromTriplets(entries.begin(), entries.end());
  const Eigen::Map<const Eigen::VectorXd> b(rhs_rows.data(), row);
  const Eigen::SparseMatrix<double> normal = a.transpose() * a;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::VectorXd x = solver.solve(a.transpose() * b);
  if (solver.info() != Eigen::Success || !x.allFinite()) return false;
  uv.assign(nv, Vec2d::Zero());
  for (std::uint32_t v = 0; v < nv; ++v) {
    uv[v].x() = column[v] >= 0 ? x[column[v]] : pinned[v];
    uv[v].y() = column[nv + v] >= 0 ? x[column[nv + v]] : pinned[nv + v];
  }
  return true;
}

}  // namespace

Flattening flatten_chart(const Mesh& mesh, const ChartMesh& chart) {
  Flattening result;
  if (chart.triangles.size() == 1) {
    const Triangle& t = chart.triangles[0];
    const Vec3d q0 = position(mesh, chart, t[0]), q1 = position(mesh, chart, t[1]), q2 = position(mesh, chart, t[2]);
    result.uv.assign(chart.local_to_mesh.size(), Vec2d::Zero());
    if ((q1 - q0).cross(q2 - q0).squaredNorm() > 0) {
      const std::array<Vec2d, 3> p = local_frame(q0, q1, q2);
      for (int k = 0; k < 3; ++k) result.uv[t[k]] = p[k];
    } else {  // zero area: lay the corners out along a line, keeping their distances from corner 0
      const Vec3d e = (q1 - q0).squaredNorm() >= (q2 - q0).squaredNorm() ? q1 - q0 : q2 - q0;
      const Vec3d dir = e.squaredNorm() > 0 ? Vec3d(e.normalized()) : Vec3d::UnitX();
      result.uv[t[1]] = {(q1 - q0).dot(dir), 0};
      result.uv[t[2]] = {(q2 - q0).dot(dir), 0};
    }
    return result;
  }
  if (!lscm(mesh, chart, result.uv)) {
    result.uv = project_to_plane(mesh, chart);
    result.solved = false;
  }
  // Scale so that UV area equals surface area, and count flips.
  double area_3d = 0, area_uv = 0;
  for (const Triangle& t : chart.triangles) {
    const Vec3d q0 = position(mesh, chart, t[0]), q1 = position(mesh, chart, t[1]), q2 = position(mesh, chart, t[2]);
    const double a3 = 0.5 * (q1 - q0).cross(q2 - q0).norm();
    const double auv = 0.5 * cross2(result.uv[t[1]] - result.uv[t[0]], result.uv[t[2]] - result.uv[t[0]]);
    area_3d += a3;
    area_uv += auv;
    if (a3 > 0 && !(auv > 0)) ++result.flipped;
  }
  if (area_uv > 0 && area_3d > 0) {
    const double scale = std::sqrt(area_3d / area_uv);
    for (Vec2d& p : result.uv) p *= scale;
  }
  // Flip counts again after scaling cannot change; a tiny UV triangle that underflowed is still caught above.
  result.boundary_crosses = boundary_crosses(chart, result.uv);
  return result;
}

TriangleStretch triangle_stretch(const Vec3d& q0, const Vec3d& q1, const Vec3d& q2, const Vec2d& p0, const Vec2d& p1,
                                 const Vec2d& p2) {
  const double area2 = cross2(p1 - p0, p2 - p0);  // twice the signed UV area
  if (!(area2 > 0)) return {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  // Partial derivatives of the map from UV (s, t) to 3D.
  const Vec3d ss = (q0 * (p1.y() - p2.y()) + q1 * (p2.y() - p0.y()) + q2 * (p0.y() - p1.y())) / area2;
  const Vec3d st = (q0 * (p2.x() - p1.x()) + q1 * (p0.x() - p2.x()) + q2 * (p1.x() - p0.x())) / area2;
  const double a = ss.dot(ss), b = ss.dot(st), c = st.dot(st);
  TriangleStretch s;
  s.l2 = std::sqrt(0.5 * (a + c));
  s.linf = std::sqrt(0.5 * ((a + c) + std::sqrt((a - c) * (a - c) + 4 * b * b)));
  return s;
}

ChartStretch chart_stretch(const Mesh& mesh, const ChartMesh& chart, const std::vector<Vec2d>& uv) {
  ChartStretch s;
  s.linf = 0;
  for (const Triangle& t : chart.triangles) {
    const Vec3d q0 = position(mesh, chart, t[0]), q1 = position(mesh, chart, t[1]), q2 = position(mesh, chart, t[2]);
    const double a3 = 0.5 * (q1 - q0).cross(q2 - q0).norm();
    if (!(a3 > 0)) continue;
    const TriangleStretch ts = triangle_stretch(q0, q1, q2, uv[t[0]], uv[t[1]], uv[t[2]]);
    s.area += a3;
    s.l2_squared_area += a3 * ts.l2 * ts.l2;
    s.linf = std::max(s.linf, ts.linf);
  }
  s.l2 = s.area > 0 ? std::sqrt(s.l2_squared_area / s.area) : 1.0;
  if (s.area == 0) s.linf = 1.0;
  return s;
}

}  // namespace scanpaint::atlas
