#include "atlas_validity.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace scanpaint::atlas::test {
namespace {

using Vec2d = Eigen::Vector2d;

double orient(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// Separating axis test on the six edge normals: true when the interiors overlap by more than eps.
bool interiors_overlap(const std::array<Vec2d, 3>& p, const std::array<Vec2d, 3>& q, double eps) {
  for (const auto* tri : {&p, &q})
    for (int k = 0; k < 3; ++k) {
      const Vec2d e = (*tri)[(k + 1) % 3] - (*tri)[k];
      const Vec2d axis = Vec2d(-e.y(), e.x()).normalized();
      double p_lo = 1e300, p_hi = -1e300, q_lo = 1e300, q_hi = -1e300;
      for (int j = 0; j < 3; ++j) {
        p_lo = std::min(p_lo, axis.dot(p[j]));
        p_hi = std::max(p_hi, axis.dot(p[j]));
        q_lo = std::min(q_lo, axis.dot(q[j]));
        q_hi = std::max(q_hi, axis.dot(q[j]));
      }
      if (p_hi <= q_lo + eps || q_hi <= p_lo + eps) return false;
    }
  return true;
}

double area3(const Mesh& mesh, const Triangle& t) { return 0.5 * face_normal_weighted(mesh, t).norm(); }

}  // namespace

ValidityReport check_atlas(const Mesh& mesh, const Atlas& atlas) {
  ValidityReport r;
  auto problem = [&](const std::string& s) {
    if (r.first_problem.empty()) r.first_problem = s;
  };
  const std::size_t nf = mesh.face_count();
  std::vector<std::array<Vec2d, 3>> uv(nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) uv[f][k] = mesh.uvs[mesh.uv_triangles[f][k]].cast<double>();
  for (const Vec2f& p : mesh.uvs)
    if (!(p.x() >= 0 && p.x() <= 1 && p.y() >= 0 && p.y() <= 1)) ++r.outside;
  for (std::size_t f = 0; f < nf; ++f)
    if (area3(mesh, mesh.triangles[f]) > 0 && !(orient(uv[f][0], uv[f][1], uv[f][2]) > 0)) {
      ++r.flipped;
      problem("face " + std::to_string(f) + " flipped");
    }
  // UV indices belong to one chart each.
  std::vector<std::int64_t> owner(mesh.uvs.size(), -1);
  for (std::size_t f = 0; f < nf; ++f)
    for (const std::uint32_t i : mesh.uv_triangles[f]) {
      if (owner[i] >= 0 && owner[i] != atlas.face_chart[f]) ++r.shared_across_charts;
      owner[i] = atlas.face_chart[f];
    }
  // Charts as discs, from the UV triangles alone: V - E + F over the UV indices, and boundary loops as the
  // connected components of the edges used once.
  std::map<std::uint32_t, std::vector<std::uint32_t>> chart_faces;
  for (std::uint32_t f = 0; f < nf; ++f) chart_faces[atlas.face_chart[f]].push_back(f);
  r.charts = chart_faces.size();
  for (const auto& [c, faces] : chart_faces) {
    std::set<std::uint32_t> vertices;
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (const std::uint32_t f : faces) {
      const Triangle& t = mesh.uv_triangles[f];
      for (int k = 0; k < 3; ++k) {
        vertices.insert(t[k]);
        ++edges[std::minmax(t[k], t[(k + 1) % 3])];
      }
    }
    std::map<std::uint32_t, std::vector<std::uint32_t>> boundary;
    for (const auto& [e, count] : edges)
      if (count == 1) {
        boundary[e.first].push_back(e.second);
        boundary[e.second].push_back(e.first);
      }
    bool simple = true;
    for (const auto& [v, nbrs] : boundary) simple = simple && nbrs.size() == 2;
    std::set<std::uint32_t> seen;
    int loops = 0;
    for (const auto& [v, nbrs] : boundary) {
      if (seen.count(v)) continue;
      ++loops;
      std::vector<std::uint32_t> stack{v};
      seen.insert(v);
      while (!stack.empty()) {
        const std::uint32_t w = stack.back();
        stack.pop_back();
        for (const std::uint32_t x : boundary[w])
          if (seen.insert(x).second) stack.push_back(x);
      }
    }
    const long euler = static_cast<long>(vertices.size()) - static_cast<long>(edges.size()) + static_cast<long>(faces.size());
    if (euler != 1 || loops != 1 || !simple) {
      ++r.not_discs;
      problem("chart " + std::to_string(c) + ": V - E + F = " + std::to_string(euler) + ", " + std::to_string(loops) +
              " boundary loops");
    }
  }
  // Overlaps: bucket triangles by UV box into a grid, test every pair sharing a cell once.
  const int cells = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(nf)) / 2));
  std::vector<std::vector<std::uint32_t>> grid(static_cast<std::size_t>(cells) * cells);
  auto cell = [&](double x) { return std::clamp(static_cast<int>(x * cells), 0, cells - 1); };
  for (std::uint32_t f = 0; f < nf; ++f) {
    Vec2d lo = uv[f][0].cwiseMin(uv[f][1]).cwiseMin(uv[f][2]), hi = uv[f][0].cwiseMax(uv[f][1]).cwiseMax(uv[f][2]);
    for (int y = cell(lo.y()); y <= cell(hi.y()); ++y)
      for (int x = cell(lo.x()); x <= cell(hi.x()); ++x) grid[static_cast<std::size_t>(y) * cells + x].push_back(f);
  }
  std::set<std::pair<std::uint32_t, std::uint32_t>> tested;
  for (const auto& bucket : grid)
    for (std::size_t i = 0; i < bucket.size(); ++i)
      for (std::size_t j = i + 1; j < bucket.size(); ++j) {
        const std::uint32_t f = bucket[i], g = bucket[j];
        if (!tested.insert({f, g}).second) continue;
        if (interiors_overlap(uv[f], uv[g], 1e-7)) {
          ++r.overlapping_pairs;
          problem("faces " + std::to_string(f) + " and " + std::to_string(g) + " overlap in UV");
        }
      }
  return r;
}

Mesh torus(int n, int m) {
  Mesh mesh;
  const double big = 2.0, small = 0.7;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double a = 2 * M_PI * i / n, b = 2 * M_PI * j / m;
      mesh.positions.emplace_back(static_cast<float>((big + small * std::cos(b)) * std::cos(a)),
                                  static_cast<float>((big + small * std::cos(b)) * std::sin(a)),
                                  static_cast<float>(small * std::sin(b)));
    }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(((i + n) % n) * m + (j + m) % m); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return mesh;
}

}  // namespace scanpaint::atlas::test
