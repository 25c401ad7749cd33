#include "atlas/charts.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>

#include "core/errors.h"

namespace scanpaint::atlas {
namespace {

struct HalfEdgeKey {
  std::uint64_t edge;  // min vertex << 32 | max vertex
  std::uint32_t face;
  std::uint8_t k;
};

Vec3d face_normal_d(const Mesh& mesh, std::uint32_t f) {
  const Triangle& t = mesh.triangles[f];
  const Vec3d a = mesh.positions[t[0]].cast<double>();
  return (mesh.positions[t[1]].cast<double>() - a).cross(mesh.positions[t[2]].cast<double>() - a);
}

bool degenerate_face(const Mesh& mesh, std::uint32_t f) {
  const Triangle& t = mesh.triangles[f];
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return true;
  return face_normal_d(mesh, f).squaredNorm() == 0.0;
}

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  std::uint32_t find(std::uint32_t a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
    return a;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// Index of face f in the sorted face list, or -1.
std::int64_t local_index(std::span<const std::uint32_t> sorted_faces, std::int32_t f) {
  if (f < 0) return -1;
  const auto it = std::lower_bound(sorted_faces.begin(), sorted_faces.end(), static_cast<std::uint32_t>(f));
  if (it == sorted_faces.end() || *it != static_cast<std::uint32_t>(f)) return -1;
  return it - sorted_faces.begin();
}

}  // namespace

FaceAdjacency build_face_adjacency(const Mesh& mesh) {
  const std::size_t nf = mesh.face_count();
  FaceAdjacency adjacency;
  adjacency.neighbour.assign(nf, {-1, -1, -1});
  adjacency.opposite_edge.assign(nf, {0, 0, 0});
  std::vector<HalfEdgeKey> keys;
  keys.reserve(3 * nf);
  for (std::uint32_t f = 0; f < nf; ++f) {
    if (degenerate_face(mesh, f)) continue;
    const Triangle& t = mesh.triangles[f];
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      keys.push_back({(static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b), f, k});
    }
  }
  tbb::parallel_sort(keys.begin(), keys.end(), [](const HalfEdgeKey& x, const HalfEdgeKey& y) {
    return x.edge != y.edge ? x.edge < y.edge : x.face != y.face ? x.face < y.face : x.k < y.k;
  });
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j].edge == keys[i].edge) ++j;
    if (j - i == 2) {
      const HalfEdgeKey& x = keys[i];
      const HalfEdgeKey& y = keys[i + 1];
      // Consistently oriented neighbours run the shared edge in opposite directions.
      if (mesh.triangles[x.face][x.k] != mesh.triangles[y.face][y.k]) {
        adjacency.neighbour[x.face][x.k] = static_cast<std::int32_t>(y.face);
        adjacency.opposite_edge[x.face][x.k] = y.k;
        adjacency.neighbour[y.face][y.k] = static_cast<std::int32_t>(x.face);
        adjacency.opposite_edge[y.face][y.k] = x.k;
      }
    }
    i = j;
  }
  return adjacency;
}

std::vector<std::uint32_t> segment_charts(const Mesh& mesh, const FaceAdjacency& adjacency,
                                          const SegmentOptions& options) {
  const std::size_t nf = mesh.face_count();
  const double cos_cone = std::cos(options.max_cone_deg * M_PI / 180.0);
  const double cos_crease = std::cos(options.max_crease_deg * M_PI / 180.0);
  std::vector<Vec3d> normal(nf);
  std::vector<double> area(nf);
  for (std::uint32_t f = 0; f < nf; ++f) {
    const Vec3d n = face_normal_d(mesh, f);
    area[f] = 0.5 * n.norm();
    normal[f] = area[f] > 0 ? Vec3d(n / (2 * area[f])) : Vec3d::Zero();
  }
  // Seeds: flattest faces first (least normal change to any neighbour), so charts start inside flat regions.
  std::vector<double> roughness(nf, 0.0);
  for (std::uint32_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (const std::int32_t g = adjacency.neighbour[f][k]; g >= 0)
        roughness[f] = std::max(roughness[f], 1.0 - normal[f].dot(normal[g]));
  std::vector<std::uint32_t> order(nf);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return roughness[a] < roughness[b]; });

  constexpr std::uint32_t kNone = ~0u;
  std::vector<std::uint32_t> chart(nf, kNone);
  std::vector<std::uint32_t> vertex_stamp(mesh.vertex_count(), kNone);
  using Candidate = std::pair<double, std::uint32_t>;  // cost, face
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> heap;
  std::uint32_t charts = 0;
  for (const std::uint32_t seed : order) {
    if (chart[seed] != kNone) continue;
    const std::uint32_t c = charts++;
    Vec3d normal_sum = Vec3d::Zero();
    auto add = [&](std::uint32_t f) {
      chart[f] = c;
      normal_sum += area[f] * normal[f];
      for (const std::uint32_t v : mesh.triangles[f]) vertex_stamp[v] = c;
      for (int k = 0; k < 3; ++k) {
        const std::int32_t g = adjacency.neighbour[f][k];
        if (g >= 0 && chart[g] == kNone && normal[f].dot(normal[g]) >= cos_crease)
          heap.push({1.0 - normal[g].dot(normal_sum.normalized()), static_cast<std::uint32_t>(g)});
      }
    };
    add(seed);
    if (area[seed] == 0) continue;  // a zero-area face is a chart of its own
    while (!heap.empty()) {
      const auto [cost, f] = heap.top();
      heap.pop();
      if (chart[f] != kNone) continue;
      const Vec3d mean = normal_sum.normalized();
      const double deviation = normal[f].dot(mean);
      if (1.0 - deviation > cost + 1e-9) {  // the mean moved since it was queued: queue it at its new cost
        heap.push({1.0 - deviation, f});
        continue;
      }
      if (deviation < cos_cone) continue;
      // Keep the chart a disc: the face must meet it along one edge with its third vertex outside the
      // chart, or along two or three edges; touching the chart at its third vertex only would close a loop.
      int shared_edges = 0, shared_vertices = 0;
      for (int k = 0; k < 3; ++k) {
        const std::int32_t g = adjacency.neighbour[f][k];
        if (g >= 0 && chart[g] == c) ++shared_edges;
        if (vertex_stamp[mesh.triangles[f][k]] == c) ++shared_vertices;
      }
      if (!(shared_edges >= 2 || (shared_edges == 1 && shared_vertices == 2))) continue;
      add(f);
    }
  }
  return chart;
}

ChartMesh build_chart_mesh(const Mesh& mesh, const FaceAdjacency& adjacency, std::vector<std::uint32_t> faces) {
  std::sort(faces.begin(), faces.end());
  ChartMesh chart;
  const std::size_t n = faces.size();
  UnionFind corners(3 * n);
  std::vector<std::int64_t> across(3 * n, -1);  // local face across each edge, inside the chart
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t f = faces[i];
    for (int k = 0; k < 3; ++k) {
      const std::int64_t j = local_index(faces, adjacency.neighbour[f][k]);
      across[3 * i + k] = j;
      if (j < 0) {
        ++chart.boundary_edges;
        continue;
      }
      if (static_cast<std::size_t>(j) < i) continue;  // each inner edge once
      ++chart.inner_edges;
      const int kk = adjacency.opposite_edge[f][k];
      // Edge k runs corner k -> k+1; the neighbour's edge kk runs the other way.
      corners.unite(static_cast<std::uint32_t>(3 * i + k), static_cast<std::uint32_t>(3 * j + (kk + 1) % 3));
      corners.unite(static_cast<std::uint32_t>(3 * i + (k + 1) % 3), static_cast<std::uint32_t>(3 * j + kk));
    }
  }
  std::vector<std::uint32_t> local(3 * n, ~0u);
  chart.triangles.resize(n);
  for (std::size_t c = 0; c < 3 * n; ++c) {
    const std::uint32_t root = corners.find(static_cast<std::uint32_t>(c));
    if (local[root] == ~0u) {
      local[root] = static_cast<std::uint32_t>(chart.local_to_mesh.size());
      chart.local_to_mesh.push_back(mesh.triangles[faces[root / 3]][root % 3]);
    }
    chart.triangles[c / 3][c % 3] = local[root];
  }
  // Boundary loops: each boundary local vertex must start exactly one boundary edge.
  std::vector<std::uint32_t> next(chart.local_to_mesh.size(), ~0u);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      if (across[3 * i + k] >= 0) continue;
      const std::uint32_t a = chart.triangles[i][k], b = chart.triangles[i][(k + 1) % 3];
      if (next[a] != ~0u || a == b) chart.manifold_boundary = false;
      next[a] = b;
    }
  std::vector<char> seen(next.size(), 0);
  for (std::uint32_t v = 0; v < next.size(); ++v) {
    if (next[v] == ~0u || seen[v]) continue;
    ++chart.boundary_loops;
    std::uint32_t w = v;
    while (w != ~0u && !seen[w]) {
      seen[w] = 1;
      w = next[w];
    }
    if (w != v) chart.manifold_boundary = false;  // a chain that does not close
  }
  chart.faces = std::move(faces);
  return chart;
}

std::array<std::vector<std::uint32_t>, 2> split_chart(const FaceAdjacency& adjacency,
                                                      std::span<const std::uint32_t> sorted_faces) {
  const std::size_t n = sorted_faces.size();
  SCANPAINT_CHECK(n >= 2, "a chart of one face cannot be split");
  auto neighbours = [&](std::size_t i, auto&& visit) {
    for (int k = 0; k < 3; ++k)
      if (const std::int64_t j = local_index(sorted_faces, adjacency.neighbour[sorted_faces[i]][k]); j >= 0)
        visit(static_cast<std::size_t>(j));
  };
  // Breadth-first from the given sources; label[i] = the source that reached i first.
  std::vector<int> label(n);
  auto flood = [&](std::initializer_list<std::size_t> sources) {
    std::fill(label.begin(), label.end(), -1);
    std::vector<std::size_t> queue;
    int s = 0;
    for (const std::size_t src : sources) {
      label[src] = s++;
      queue.push_back(src);
    }
    for (std::size_t head = 0; head < queue.size(); ++head)
      neighbours(queue[head], [&](std::size_t j) {
        if (label[j] < 0) {
          label[j] = label[queue[head]];
          queue.push_back(j);
        }
      });
    return queue;  // in breadth-first order: the last is farthest
  };
  const std::size_t a = flood({0}).back();
  const std::vector<std::size_t> from_a = flood({a});
  if (from_a.size() < n) {
    // The faces are not connected across inner edges: the part reached from a against the rest.
    std::array<std::vector<std::uint32_t>, 2> parts;
    for (std::size_t i = 0; i < n; ++i) parts[label[i] == 0 ? 0 : 1].push_back(sorted_faces[i]);
    return parts;
  }
  const std::size_t b = from_a.back();
  flood({a, b});
  std::array<std::vector<std::uint32_t>, 2> parts;
  for (std::size_t i = 0; i < n; ++i) parts[label[i] == 0 ? 0 : 1].push_back(sorted_faces[i]);
  if (parts[1].empty()) {  // a == b cannot happen with two connected faces, but stay safe
    parts[1].push_back(parts[0].back());
    parts[0].pop_back();
  }
  return parts;
}

}  // namespace scanpaint::atlas
