#include "core/topology.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <numeric>

#include "core/errors.h"
#include "core/memory.h"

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
  std::vector<std::uint32_t> offsets = make_huge_vector<std::uint32_t>(counts.size() + 1);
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

namespace {

// The distinct vertices of a face, in order, without repeats (a degenerate face may name one twice).
int distinct_vertices(const Triangle& t, std::uint32_t out[3]) {
  int n = 0;
  out[n++] = t[0];
  if (t[1] != t[0]) out[n++] = t[1];
  if (t[2] != t[0] && t[2] != t[1]) out[n++] = t[2];
  return n;
}

// Faces per vertex, counted in parallel.
// Work on the faces split by vertex range: each task streams over all faces (sequential reads are cheap) and
// handles only the vertices of its own range, so no two tasks write the same row and, since every task visits
// faces in order, rows come out sorted by face without atomics or sorting.
template <class Fn>
void for_each_vertex_range(std::size_t vertex_count, Fn&& fn) {
  const std::size_t parts = std::max<std::size_t>(1, static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()));
  tbb::parallel_for(std::size_t{0}, parts, [&](std::size_t part) {
    fn(static_cast<std::uint32_t>(vertex_count * part / parts), static_cast<std::uint32_t>(vertex_count * (part + 1) / parts));
  });
}

// Faces per vertex.
std::vector<std::uint32_t> count_vertex_faces(const Mesh& mesh) {
  std::vector<std::uint32_t> counts = make_huge_vector<std::uint32_t>(mesh.positions.size(), 0);
  for_each_vertex_range(mesh.positions.size(), [&](std::uint32_t lo, std::uint32_t hi) {
    std::uint32_t vs[3];
    for (const Triangle& t : mesh.triangles) {
      const int n = distinct_vertices(t, vs);
      for (int k = 0; k < n; ++k)
        if (vs[k] >= lo && vs[k] < hi) ++counts[vs[k]];
    }
  });
  return counts;
}

}  // namespace

Csr build_vertex_faces(const Mesh& mesh) {
  std::vector<std::uint32_t> cursor = count_vertex_faces(mesh);
  std::vector<std::uint32_t> offsets = offsets_from_counts(cursor);
  std::copy(offsets.begin(), offsets.end() - 1, cursor.begin());
  std::vector<std::uint32_t> indices = make_huge_vector<std::uint32_t>(offsets.back());
  const auto face_count = static_cast<std::uint32_t>(mesh.triangles.size());
  for_each_vertex_range(mesh.positions.size(), [&](std::uint32_t lo, std::uint32_t hi) {
    std::uint32_t vs[3];
    for (std::uint32_t f = 0; f < face_count; ++f) {
      const int n = distinct_vertices(mesh.triangles[f], vs);
      for (int k = 0; k < n; ++k)
        if (vs[k] >= lo && vs[k] < hi) indices[cursor[vs[k]]++] = f;
    }
  });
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
  // Both adjacencies from one scatter over the faces: a face's slot in row v of vertex→face also reserves two
  // entries in a candidate buffer for row v of vertex→vertex (the face's other two vertices). Rows are then
  // sorted and deduplicated in place and compacted. Streaming over faces once is far cheaper than gathering
  // every vertex's faces again.
  const std::size_t n = mesh.positions.size();
  std::vector<std::uint32_t> cursor = count_vertex_faces(mesh);
  std::vector<std::uint32_t> vf_offsets = offsets_from_counts(cursor);
  std::copy(vf_offsets.begin(), vf_offsets.end() - 1, cursor.begin());
  std::vector<std::uint32_t> vf_indices = make_huge_vector<std::uint32_t>(vf_offsets.back());
  std::vector<std::uint32_t> candidates = make_huge_vector<std::uint32_t>(2 * static_cast<std::size_t>(vf_offsets.back()));
  const auto face_count = static_cast<std::uint32_t>(mesh.triangles.size());
  for_each_vertex_range(n, [&](std::uint32_t lo, std::uint32_t hi) {
    for (std::uint32_t f = 0; f < face_count; ++f) {
      const Triangle& t = mesh.triangles[f];
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = t[k];
        if (v < lo || v >= hi) continue;
        if ((k >= 1 && v == t[0]) || (k == 2 && v == t[1])) continue;  // repeated in this face
        const std::size_t slot = cursor[v]++;
        vf_indices[slot] = f;
        candidates[2 * slot] = t[(k + 1) % 3];
        candidates[2 * slot + 1] = t[(k + 2) % 3];
      }
    }
  });
  std::vector<std::uint32_t>& vv_counts = cursor;  // reused
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const auto begin = candidates.begin() + 2 * static_cast<std::ptrdiff_t>(vf_offsets[v]);
      auto end = candidates.begin() + 2 * static_cast<std::ptrdiff_t>(vf_offsets[v + 1]);
      end = std::remove(begin, end, static_cast<std::uint32_t>(v));
      std::sort(begin, end);
      end = std::unique(begin, end);
      vv_counts[v] = static_cast<std::uint32_t>(end - begin);
    }
  });
  std::vector<std::uint32_t> vv_offsets = offsets_from_counts(vv_counts);
  std::vector<std::uint32_t> vv_indices = make_huge_vector<std::uint32_t>(vv_offsets.back());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const auto from = candidates.begin() + 2 * static_cast<std::ptrdiff_t>(vf_offsets[v]);
      std::copy(from, from + vv_counts[v], vv_indices.begin() + vv_offsets[v]);
    }
  });
  cursor = {};
  candidates = {};
  Topology topology;
  topology.vertex_faces = Csr(std::move(vf_offsets), std::move(vf_indices));
  topology.vertex_vertices = Csr(std::move(vv_offsets), std::move(vv_indices));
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
