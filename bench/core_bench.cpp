// Topology build, voxel-hash build and queries, and memory per vertex, on the bunny subdivided up to 17.8M
// triangles. The subdivided meshes are built once per process.

#include <benchmark/benchmark.h>

#include <map>
#include <random>

#include "bench_meshes.h"
#include "core/subdivide.h"
#include "core/topology.h"
#include "core/voxel_hash.h"
#include "io/mesh_io.h"

namespace scanpaint {
namespace {

const Mesh& bunny(int levels) { return bench::subdivided_bunny(levels); }

void BM_TopologyBuild(benchmark::State& state) {
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    Topology t = build_topology(mesh);
    benchmark::DoNotOptimize(t.vertex_vertices.indices().data());
  }
  state.counters["faces"] = static_cast<double>(mesh.face_count());
  state.counters["vertices"] = static_cast<double>(mesh.vertex_count());
}
BENCHMARK(BM_TopologyBuild)->Arg(0)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VoxelHashBuild(benchmark::State& state) {
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  const float size = VoxelHash::suggest_voxel_size(mesh);
  for (auto _ : state) {
    VoxelHash h(mesh.positions, size);
    benchmark::DoNotOptimize(h.occupied_voxels());
  }
}
BENCHMARK(BM_VoxelHashBuild)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VoxelHashRadiusQuery(benchmark::State& state) {
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  const VoxelHash h(mesh.positions, VoxelHash::suggest_voxel_size(mesh));
  const float radius = 0.01f * bounds(mesh).diagonal();
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::size_t> pick(0, mesh.vertex_count() - 1);
  std::vector<std::uint32_t> out;
  std::size_t found = 0;
  for (auto _ : state) {
    out.clear();
    h.query_radius(mesh.positions[pick(rng)], radius, out);
    found += out.size();
  }
  state.counters["vertices_per_query"] = static_cast<double>(found) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_VoxelHashRadiusQuery)->Arg(0)->Arg(4)->Unit(benchmark::kMicrosecond);

void BM_VoxelHashNearest(benchmark::State& state) {
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  const VoxelHash h(mesh.positions, VoxelHash::suggest_voxel_size(mesh));
  const float offset = 0.005f * bounds(mesh).diagonal();
  std::mt19937 rng(2);
  std::uniform_int_distribution<std::size_t> pick(0, mesh.vertex_count() - 1);
  for (auto _ : state) benchmark::DoNotOptimize(h.nearest(mesh.positions[pick(rng)] + Vec3f::Constant(offset)));
}
BENCHMARK(BM_VoxelHashNearest)->Arg(0)->Arg(4)->Unit(benchmark::kMicrosecond);

// Not a timing: the bytes per vertex of mesh + topology + voxel hash, reported as counters.
void BM_MemoryPerVertex(benchmark::State& state) {
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  Mesh copy = mesh;
  copy.ensure_colors();
  copy.ensure_materials();
  if (!copy.has_normals()) compute_vertex_normals(copy);
  std::size_t mesh_bytes = 0, topo_bytes = 0, hash_bytes = 0;
  for (auto _ : state) {
    const Topology t = build_topology(copy);
    const VoxelHash h(copy.positions, VoxelHash::suggest_voxel_size(copy));
    mesh_bytes = copy.memory_bytes();
    topo_bytes = t.memory_bytes();
    hash_bytes = h.memory_bytes();
  }
  const double n = static_cast<double>(copy.vertex_count());
  state.counters["mesh_B_per_vertex"] = static_cast<double>(mesh_bytes) / n;
  state.counters["topology_B_per_vertex"] = static_cast<double>(topo_bytes) / n;
  state.counters["voxel_hash_B_per_vertex"] = static_cast<double>(hash_bytes) / n;
  state.counters["total_B_per_vertex"] = static_cast<double>(mesh_bytes + topo_bytes + hash_bytes) / n;
}
BENCHMARK(BM_MemoryPerVertex)->Arg(0)->Arg(4)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_Subdivide(benchmark::State& state) {
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  const Topology t = build_topology(mesh);
  for (auto _ : state) benchmark::DoNotOptimize(subdivide_midpoint(mesh, t).positions.data());
}
BENCHMARK(BM_Subdivide)->Arg(0)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace scanpaint

BENCHMARK_MAIN();
