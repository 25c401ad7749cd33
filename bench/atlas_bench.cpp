// Automatic UV atlas (atlas/atlas.h) on the glmark2 bunny and its 1->4 subdivisions, and baking both ways.
// The texel size gives about a 2048^2 texture at 70k triangles and 4096^2 at 1.1M (the surface area is the
// same: midpoint subdivision keeps the faces' planes). Counters: charts, texture size, Sander's L2 stretch,
// the worst triangle's L-infinity stretch, the used area fraction and the charts split after flattening.

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>

#include "atlas/atlas.h"
#include "atlas/bake.h"
#include "bench_meshes.h"
#include "core/subdivide.h"
#include "io/mesh_io.h"

namespace scanpaint {
namespace {

const Mesh& bunny(int levels) { return bench::subdivided_bunny(levels); }

double texel_size_for(const Mesh& mesh, int side) {
  double area = 0;
  for (const Triangle& t : mesh.triangles) area += 0.5 * face_normal_weighted(mesh, t).norm();
  return std::sqrt(area / (0.7 * side * side));
}

void report(benchmark::State& state, const Mesh& mesh, const atlas::Atlas& a) {
  state.counters["faces"] = static_cast<double>(mesh.face_count());
  state.counters["charts"] = static_cast<double>(a.charts.size());
  state.counters["width"] = a.width;
  state.counters["height"] = a.height;
  state.counters["l2_stretch"] = a.l2_stretch;
  state.counters["linf_stretch"] = a.linf_stretch;
  state.counters["area_fraction"] = a.area_fraction;
  state.counters["splits_not_disc"] = static_cast<double>(a.splits_not_disc);
  state.counters["splits_flipped"] = static_cast<double>(a.splits_flipped);
  state.counters["splits_crossing"] = static_cast<double>(a.splits_crossing);
}

// Arguments: subdivision levels, texture side the texel size aims at.
void BM_Atlas(benchmark::State& state) {
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  atlas::AtlasOptions options;
  options.texel_size = texel_size_for(mesh, static_cast<int>(state.range(1)));
  atlas::Atlas a;
  for (auto _ : state) {
    a = atlas::compute_atlas(mesh, options);
    benchmark::DoNotOptimize(a.uvs.data());
  }
  report(state, mesh, a);
}
BENCHMARK(BM_Atlas)->Args({0, 2048})->Args({2, 4096})->Unit(benchmark::kMillisecond)->UseRealTime();

// Vertex colours -> texture, and texture -> vertex colours (least squares, and the one-ring average).
void BM_Bake(benchmark::State& state) {
  Mesh mesh = bunny(static_cast<int>(state.range(0)));
  atlas::AtlasOptions options;
  options.texel_size = texel_size_for(mesh, static_cast<int>(state.range(1)));
  const atlas::Atlas a = atlas::compute_atlas(mesh, options);
  atlas::apply_atlas(mesh, a);
  mesh.ensure_colors({200, 120, 40, 255});
  const int direction = static_cast<int>(state.range(2));
  if (direction != 0) mesh.textures = {atlas::bake_vertex_colors(mesh, a.width, a.height)};
  for (auto _ : state) {
    if (direction == 0) {
      benchmark::DoNotOptimize(atlas::bake_vertex_colors(mesh, a.width, a.height).texels.data());
    } else {
      const auto rule = direction == 1 ? atlas::TextureToVertexRule::least_squares
                                       : atlas::TextureToVertexRule::one_ring_average;
      benchmark::DoNotOptimize(atlas::vertex_colors_from_texture(mesh, rule).data());
    }
  }
  state.counters["texels"] = static_cast<double>(a.width) * a.height;
}
BENCHMARK(BM_Bake)
    ->ArgNames({"levels", "side", "direction"})
    ->Args({0, 2048, 0})
    ->Args({0, 2048, 1})
    ->Args({0, 2048, 2})
    ->Args({2, 4096, 0})
    ->Args({2, 4096, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace scanpaint

BENCHMARK_MAIN();
