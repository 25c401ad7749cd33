#include "core/remesh.h"

#include <algorithm>
#include <iterator>
#include <stdexcept>

namespace scanpaint {
namespace {

// An edge defers to a longer edge of a triangle it borders unless that one is within this factor (squared):
// longest-edge bisection, which keeps angles bounded below instead of cutting slivers.
constexpr float kRemeshLongerFactor = 1.0001f;

std::uint8_t remesh_mean_byte(std::uint8_t a, std::uint8_t b) {
  return static_cast<std::uint8_t>((static_cast<unsigned>(a) + b + 1u) / 2u);
}

void push_long_edge(EdgeSplitScratch& scratch, const std::vector<Vec3f>& positions, std::uint32_t a,
                    std::uint32_t b, float limit_squared) {
  const float length_squared = (positions[a] - positions[b]).squaredNorm();
  if (!(length_squared > limit_squared)) return;
  scratch.heap.push_back({length_squared, std::min(a, b), std::max(a, b)});
  std::push_heap(scratch.heap.begin(), scratch.heap.end());
}

void faces_on_edge(const EditableTopology& topology, std::uint32_t a, std::uint32_t b,
                   std::vector<std::uint32_t>& out) {
  out.clear();
  const auto fa = topology.faces(a), fb = topology.faces(b);
  std::set_intersection(fa.begin(), fa.end(), fb.begin(), fb.end(), std::back_inserter(out));
}

void begin_record(const Mesh& mesh, const EdgeSplitOptions& options, EdgeSplitRecord& record,
                  EdgeSplitScratch& scratch) {
  if (!(options.max_edge_length > 0.0f))
    throw std::invalid_argument("edge splitting: max_edge_length must be more than 0");
  record.clear();
  record.vertices_before = mesh.vertex_count();
  record.faces_before = mesh.face_count();
  scratch.heap.clear();
}

// Pops the heap until it is empty or the cap is reached; the heap holds only edges above the bound.
std::size_t split_queued(Mesh& mesh, EditableTopology& topology, const EdgeSplitOptions& options,
                         const EdgeEligible& eligible, EdgeSplitRecord& record, EdgeSplitScratch& scratch) {
  const float limit_squared = options.max_edge_length * options.max_edge_length;
  const std::vector<Vec3f>& positions = mesh.positions;
  std::size_t splits = 0;
  while (!scratch.heap.empty() && splits < options.max_splits) {
    std::pop_heap(scratch.heap.begin(), scratch.heap.end());
    const EdgeSplitScratch::Entry e = scratch.heap.back();
    scratch.heap.pop_back();
    const auto row = topology.neighbours(e.a);
    if (!std::binary_search(row.begin(), row.end(), e.b)) continue;  // split already
    // Longest-edge bisection: a triangle on this edge with a longer edge has that one split first.
    bool deferred = false;
    faces_on_edge(topology, e.a, e.b, scratch.edge_faces);
    for (const std::uint32_t f : scratch.edge_faces) {
      const Triangle& t = mesh.triangles[f];
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t x = t[k], y = t[(k + 1) % 3];
        const float l2 = (positions[x] - positions[y]).squaredNorm();
        if (l2 > e.length_squared * kRemeshLongerFactor && l2 > limit_squared) {
          push_long_edge(scratch, positions, x, y, limit_squared);
          deferred = true;
        }
      }
    }
    if (deferred) {
      scratch.heap.push_back(e);
      std::push_heap(scratch.heap.begin(), scratch.heap.end());
      continue;
    }
    const std::uint32_t m = split_edge(mesh, topology, e.a, e.b, options.interpolate_normals, record, scratch);
    ++splits;
    for (const std::uint32_t w : topology.neighbours(m))
      if (!eligible || eligible(m, w)) push_long_edge(scratch, positions, m, w, limit_squared);
  }
  scratch.heap.clear();
  return splits;
}

}  // namespace

std::uint32_t split_edge(Mesh& mesh, EditableTopology& topology, std::uint32_t a, std::uint32_t b,
                         bool interpolate_normal, EdgeSplitRecord& record, EdgeSplitScratch& scratch) {
  faces_on_edge(topology, a, b, scratch.edge_faces);
  const auto m = static_cast<std::uint32_t>(mesh.vertex_count());
  mesh.positions.push_back(0.5f * (mesh.positions[a] + mesh.positions[b]));
  if (mesh.has_normals()) {
    Vec3f normal = Vec3f::Zero();
    if (interpolate_normal) {
      normal = mesh.normals[a] + mesh.normals[b];
      const float length = normal.norm();
      normal = length > 0.0f ? Vec3f(normal / length) : Vec3f::Zero();
    }
    mesh.normals.push_back(normal);
  }
  if (mesh.has_colors()) {
    const Rgba8 ca = mesh.colors[a], cb = mesh.colors[b];
    mesh.colors.push_back({remesh_mean_byte(ca.r, cb.r), remesh_mean_byte(ca.g, cb.g), remesh_mean_byte(ca.b, cb.b),
                           remesh_mean_byte(ca.a, cb.a)});
  }
  if (mesh.has_materials()) {
    const Material ma = mesh.materials[a], mb = mesh.materials[b];
    mesh.materials.push_back(
        {remesh_mean_byte(ma.specular, mb.specular), remesh_mean_byte(ma.shininess, mb.shininess)});
  }
  std::vector<EditableTopology::FaceChange>& changes = scratch.changes;
  changes.clear();
  // Texture coordinates by corner: the new corner of each face gets the mean of that face's UVs at the
  // edge's ends, one new UV per distinct (UV at a, UV at b) pair, so the faces on one side of a UV seam
  // share one and each side gets its own. The appended half keeps the face's texture.
  const bool uvs = mesh.has_uvs();
  std::uint32_t shared_ua = 0, shared_ub = 0, shared_uv = 0;
  bool have_shared = false;
  for (const std::uint32_t f : scratch.edge_faces) {
    const Triangle t = mesh.triangles[f];
    int k = 0;
    while (k < 3 && !((t[k] == a && t[(k + 1) % 3] == b) || (t[k] == b && t[(k + 1) % 3] == a))) ++k;
    if (k == 3) continue;  // a degenerate face naming a and b without the edge between them
    // (x, y, c) becomes (x, m, c) in place and (m, y, c) appended: both keep the face's orientation.
    Triangle first = t, second = t;
    first[(k + 1) % 3] = m;
    second[k] = m;
    const auto g = static_cast<std::uint32_t>(mesh.face_count());
    mesh.triangles[f] = first;
    mesh.triangles.push_back(second);
    if (uvs) {
      const Triangle tu = mesh.uv_triangles[f];
      record.uv_before.push_back(tu);                 // for face f, in the order of `changes` below
      record.uv_before.push_back(Triangle{0, 0, 0});  // the appended half
      const bool a_first = t[k] == a;
      const std::uint32_t ua = a_first ? tu[k] : tu[(k + 1) % 3], ub = a_first ? tu[(k + 1) % 3] : tu[k];
      // Edges have at most a few faces, so the pairs seen are compared with the first one only; a third
      // face with yet another pair (non-manifold) just gets its own UV.
      std::uint32_t uv = 0;
      if (have_shared && shared_ua == ua && shared_ub == ub) {
        uv = shared_uv;
      } else {
        uv = static_cast<std::uint32_t>(mesh.uvs.size());
        mesh.uvs.push_back(0.5f * (mesh.uvs[ua] + mesh.uvs[ub]));
        if (!have_shared) {
          have_shared = true;
          shared_ua = ua;
          shared_ub = ub;
          shared_uv = uv;
        }
      }
      Triangle first_uv = tu, second_uv = tu;
      first_uv[(k + 1) % 3] = uv;
      second_uv[k] = uv;
      mesh.uv_triangles[f] = first_uv;
      mesh.uv_triangles.push_back(second_uv);
    }
    if (!mesh.face_textures.empty()) mesh.face_textures.push_back(mesh.face_textures[f]);
    changes.push_back({f, t});
    changes.push_back({g, std::nullopt});
  }
  topology.apply(mesh, changes);
  record.faces.insert(record.faces.end(), changes.begin(), changes.end());
  return m;
}

std::size_t split_long_edges(Mesh& mesh, EditableTopology& topology,
                             std::span<const std::pair<std::uint32_t, std::uint32_t>> seeds,
                             const EdgeSplitOptions& options, const EdgeEligible& eligible,
                             EdgeSplitRecord& record, EdgeSplitScratch& scratch) {
  begin_record(mesh, options, record, scratch);
  const float limit_squared = options.max_edge_length * options.max_edge_length;
  for (const auto& [a, b] : seeds)
    if (a != b) push_long_edge(scratch, mesh.positions, a, b, limit_squared);
  record.splits = split_queued(mesh, topology, options, eligible, record, scratch);
  return record.splits;
}

std::size_t split_edges_at(Mesh& mesh, EditableTopology& topology, std::span<const std::uint32_t> vertices,
                           const EdgeSplitOptions& options, const EdgeEligible& eligible, EdgeSplitRecord& record,
                           EdgeSplitScratch& scratch) {
  begin_record(mesh, options, record, scratch);
  const float limit_squared = options.max_edge_length * options.max_edge_length;
  for (const std::uint32_t v : vertices)
    for (const std::uint32_t w : topology.neighbours(v)) push_long_edge(scratch, mesh.positions, v, w, limit_squared);
  record.splits = split_queued(mesh, topology, options, eligible, record, scratch);
  return record.splits;
}

std::size_t refine_around(Mesh& mesh, EditableTopology& topology, std::span<const std::uint32_t> vertices,
                          const EdgeSplitOptions& options, const EdgeEligible& eligible, EdgeSplitRecord& record,
                          EdgeSplitScratch& scratch) {
  begin_record(mesh, options, record, scratch);
  const float limit_squared = options.max_edge_length * options.max_edge_length;
  for (const std::uint32_t v : vertices)
    for (const std::uint32_t f : topology.faces(v)) {
      const Triangle& t = mesh.triangles[f];
      for (int k = 0; k < 3; ++k) push_long_edge(scratch, mesh.positions, t[k], t[(k + 1) % 3], limit_squared);
    }
  record.splits = split_queued(mesh, topology, options, eligible, record, scratch);
  return record.splits;
}

}  // namespace scanpaint
