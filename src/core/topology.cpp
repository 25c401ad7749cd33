#include "core/topology.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <numeric>

#include "core/errors.h"

namespace scanpaint {

Csr::Csr(std::vector<std::uint32_t> offsets, std::vector<std::uint32_t> indices)
    : offsets_(std::move(offsets)), indices_(std::move(indices)) {
  SCANPAINT_CHECK(!offsets_.empty() && offsets_.back() == indices_.size(), "CSR offsets do not match indices");
}

std::size_t Csr::memory_bytes() const {
  return offsets_.capacity() * sizeof(std::uint32_t) + indices_.capacity() * sizeof(std::uint32_t);
}

namespace {

// Exclusive prefix sum of counts into offsets (size n + 1); throws if the total does not fit 32 bits.
std::vector<std::uint32_t> offsets_from_counts(const std::vector<std::uint32_t>& counts) {
  std::vector<std::uint32_t> offsets(counts.size() + 1);
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    offsets[i] = static_cast<std::uint32_t>(total);
    total += counts[i];
  }
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw ResourceLimit("adjacency has " + std::to_string(total) + " entries, more than 2^32 - 1");
  offsets[counts.size()] = static_cast<std::uint32_t>(total);
  return offsets;
}

// The distinct neighbours of v through its faces, sorted, written to out (a small reusable buffer).
void gather_neighbours(const Mesh& mesh, const Csr& vertex_faces, std::uint32_t v, std::vector<std::uint32_t>& out) {
  out.clear();
  for (std::uint32_t f : vertex_faces.row(v))
    for (std::uint32_t w : mesh.triangles[f])
      if (w != v) out.push_back(w);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace

Csr build_vertex_faces(const Mesh& mesh) {
  const std::size_t n = mesh.positions.size();
  std::vector<std::uint32_t> counts(n, 0);
  for (const Triangle& t : mesh.triangles) {
    ++counts[t[0]];
    if (t[1] != t[0]) ++counts[t[1]];
    if (t[2] != t[0] && t[2] != t[1]) ++counts[t[2]];
  }
  std::vector<std::uint32_t> offsets = offsets_from_counts(counts);
  std::vector<std::uint32_t> indices(offsets.back());
  // Reuse counts as the write cursor of each row; faces are visited in order, so rows come out sorted.
  std::copy(offsets.begin(), offsets.end() - 1, counts.begin());
  const auto face_count = static_cast<std::uint32_t>(mesh.triangles.size());
  for (std::uint32_t f = 0; f < face_count; ++f) {
    const Triangle& t = mesh.triangles[f];
    indices[counts[t[0]]++] = f;
    if (t[1] != t[0]) indices[counts[t[1]]++] = f;
    if (t[2] != t[0] && t[2] != t[1]) indices[counts[t[2]]++] = f;
  }
  return Csr(std::move(offsets), std::move(indices));
}

Csr build_vertex_vertices(const Mesh& mesh, const Csr& vertex_faces) {
  const std::size_t n = mesh.positions.size();
  std::vector<std::uint32_t> counts(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> buffer;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      gather_neighbours(mesh, vertex_faces, static_cast<std::uint32_t>(v), buffer);
      counts[v] = static_cast<std::uint32_t>(buffer.size());
    }
  });
  std::vector<std::uint32_t> offsets = offsets_from_counts(counts);
  counts = {};
  std::vector<std::uint32_t> indices(offsets.back());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> buffer;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      gather_neighbours(mesh, vertex_faces, static_cast<std::uint32_t>(v), buffer);
      std::copy(buffer.begin(), buffer.end(), indices.begin() + offsets[v]);
    }
  });
  return Csr(std::move(offsets), std::move(indices));
}

Topology build_topology(const Mesh& mesh) {
  Topology topology;
  topology.vertex_faces = build_vertex_faces(mesh);
  topology.vertex_vertices = build_vertex_vertices(mesh, topology.vertex_faces);
  return topology;
}

Components connected_components(const Mesh& mesh, const Topology& topology) {
  const std::size_t n = mesh.positions.size();
  Components result;
  result.label.assign(n, std::numeric_limits<std::uint32_t>::max());
  std::vector<std::uint32_t> stack;
  const Csr& vv = topology.vertex_vertices;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (result.label[seed] != std::numeric_limits<std::uint32_t>::max()) continue;
    const std::uint32_t id = result.count++;
    if (topology.vertex_faces.row_size(seed) > 0) ++result.count_with_faces;
    result.label[seed] = id;
    stack.push_back(static_cast<std::uint32_t>(seed));
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      for (std::uint32_t w : vv.row(v)) {
        if (result.label[w] == std::numeric_limits<std::uint32_t>::max()) {
          result.label[w] = id;
          stack.push_back(w);
        }
      }
    }
  }
  return result;
}

namespace {

struct EdgeCounts {
  std::size_t edges = 0, boundary = 0, nonmanifold = 0, degenerate = 0, duplicate = 0;
  EdgeCounts& operator+=(const EdgeCounts& o) {
    edges += o.edges;
    boundary += o.boundary;
    nonmanifold += o.nonmanifold;
    degenerate += o.degenerate;
    duplicate += o.duplicate;
    return *this;
  }
};

std::array<std::uint32_t, 3> sorted(const Triangle& t) {
  std::array<std::uint32_t, 3> s = t;
  std::sort(s.begin(), s.end());
  return s;
}

}  // namespace

TopologyReport analyze_topology(const Mesh& mesh, const Topology& topology) {
  const std::size_t n = mesh.positions.size();
  const Csr& vf = topology.vertex_faces;
  const Csr& vv = topology.vertex_vertices;

  // Edge (v, u) with u > v is counted at v: the number of v's faces that also use u.
  const EdgeCounts per_vertex = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 4096), EdgeCounts{},
      [&](const tbb::blocked_range<std::size_t>& r, EdgeCounts acc) {
        std::vector<std::uint32_t> uses;
        for (std::size_t vi = r.begin(); vi != r.end(); ++vi) {
          const auto v = static_cast<std::uint32_t>(vi);
          const auto neighbours = vv.row(v);
          uses.assign(neighbours.size(), 0);
          for (std::uint32_t f : vf.row(v)) {
            const auto s = sorted(mesh.triangles[f]);
            for (int k = 0; k < 3; ++k) {
              const std::uint32_t w = s[k];
              if (w <= v || (k > 0 && s[k - 1] == w)) continue;
              const auto it = std::lower_bound(neighbours.begin(), neighbours.end(), w);
              ++uses[static_cast<std::size_t>(it - neighbours.begin())];
            }
          }
          for (std::size_t i = 0; i < neighbours.size(); ++i) {
            if (neighbours[i] <= v) continue;
            ++acc.edges;
            if (uses[i] == 1) ++acc.boundary;
            if (uses[i] >= 3) ++acc.nonmanifold;
          }
        }
        return acc;
      },
      [](EdgeCounts a, const EdgeCounts& b) { return a += b; });

  // Degenerate and duplicate faces; a duplicate is found among the faces of its lowest vertex.
  const std::size_t face_count = mesh.triangles.size();
  const EdgeCounts per_face = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, face_count, 8192), EdgeCounts{},
      [&](const tbb::blocked_range<std::size_t>& r, EdgeCounts acc) {
        for (std::size_t fi = r.begin(); fi != r.end(); ++fi) {
          const Triangle& t = mesh.triangles[fi];
          const bool repeats = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
          if (repeats || face_normal_weighted(mesh, t).squaredNorm() == 0.0f) ++acc.degenerate;
          const auto s = sorted(t);
          for (std::uint32_t g : vf.row(s[0])) {
            if (g >= fi) break;  // rows are sorted by face index
            if (sorted(mesh.triangles[g]) == s) {
              ++acc.duplicate;
              break;
            }
          }
        }
        return acc;
      },
      [](EdgeCounts a, const EdgeCounts& b) { return a += b; });

  const Components components = connected_components(mesh, topology);
  TopologyReport report;
  report.vertices = n;
  report.faces = face_count;
  std::size_t unreferenced = 0;
  for (std::size_t v = 0; v < n; ++v) unreferenced += vf.row_size(v) == 0 ? 1 : 0;
  report.unreferenced_vertices = unreferenced;
  report.edges = per_vertex.edges;
  report.boundary_edges = per_vertex.boundary;
  report.nonmanifold_edges = per_vertex.nonmanifold;
  report.degenerate_faces = per_face.degenerate;
  report.duplicate_faces = per_face.duplicate;
  report.components = components.count;
  report.components_with_faces = components.count_with_faces;
  return report;
}

}  // namespace scanpaint
