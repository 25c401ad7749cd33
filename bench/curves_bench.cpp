// Tracing patch boundaries on the glmark2 bunny (34,835 vertices; subdivided once: 139k): the four sides
// of a square stroke traced into vertex chains (per stroke sample), the network's patch labels over the whole
// mesh, and the bicubic fit of the square's patch (harmonic map plus least squares). The strokes are the
// first surface hits of rays along -z over the square x in [0, 0.5], y in [-0.55, -0.05], 60 samples a side.

#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <vector>

#include "core/subdivide.h"
#include "curves/network.h"
#include "curves/patches.h"
#include "curves/surface_fit.h"
#include "curves/trace.h"
#include "io/mesh_io.h"

namespace scanpaint::curves {
namespace {

struct Scene {
  Mesh mesh;
  Topology topology;
  std::unique_ptr<spatial::SurfaceQuery> query;
  std::vector<std::vector<Vec3f>> strokes;
  CurveNetwork network;
  PatchLabels labels;
  PatchBoundary patch;
};

const Scene& scene(int levels) {
  static std::map<int, std::unique_ptr<Scene>> cache;
  auto& slot = cache[levels];
  if (slot) return *slot;
  slot = std::make_unique<Scene>();
  Scene& s = *slot;
  s.mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  if (levels > 0) s.mesh = subdivide_midpoint(s.mesh, levels);
  s.topology = build_topology(s.mesh);
  s.query = std::make_unique<spatial::SurfaceQuery>(s.mesh);
  const Eigen::Vector2f corners[5] = {{0.0f, -0.55f}, {0.5f, -0.55f}, {0.5f, -0.05f}, {0.0f, -0.05f}, {0.0f, -0.55f}};
  for (int side = 0; side < 4; ++side) {
    std::vector<Vec3f> stroke;
    for (int k = 0; k <= 60; ++k) {
      const Eigen::Vector2f p = corners[side] + (corners[side + 1] - corners[side]) * (static_cast<float>(k) / 60.0f);
      if (const auto hit = s.query->intersect(Vec3f(p.x(), p.y(), 2.0f), Vec3f(0, 0, -1)))
        stroke.push_back(hit->point + Vec3f(0, 0, 0.002f));
    }
    s.strokes.push_back(std::move(stroke));
  }
  s.network = CurveNetwork(s.mesh.vertex_count());
  TraceOptions options;
  options.max_distance = 0.05f;
  for (const auto& stroke : s.strokes)
    for (TracedChain& chain : trace_stroke(s.mesh, s.topology, *s.query, stroke, options))
      s.network.add_curve(std::move(chain.vertices), s.mesh, s.topology.vertex_vertices, 0.06f);
  s.labels = label_patches(s.mesh, s.topology, s.network);
  const NetworkGraph graph = s.network.graph();
  // The smaller of the two quadrilateral patches (the rest of the closed bunny is one too).
  for (const PatchBoundary& b : patch_boundaries(s.mesh, s.topology, s.network, graph, s.labels))
    if (b.quadrilateral() && (s.patch.loop.empty() || b.faces < s.patch.faces)) s.patch = b;
  return s;
}

void BM_TraceStroke(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  TraceOptions options;
  options.max_distance = 0.05f;
  std::size_t samples = 0, vertices = 0;
  for (auto _ : state) {
    for (const auto& stroke : s.strokes) {
      const std::vector<TracedChain> chains = trace_stroke(s.mesh, s.topology, *s.query, stroke, options);
      samples += stroke.size();
      for (const TracedChain& c : chains) vertices += c.vertices.size();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));  // items: stroke samples
  state.counters["chain_vertices"] = static_cast<double>(vertices) / static_cast<double>(state.iterations());
  state.counters["mesh_vertices"] = static_cast<double>(s.mesh.vertex_count());
}
BENCHMARK(BM_TraceStroke)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_LabelPatches(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(label_patches(s.mesh, s.topology, s.network).count);
  state.counters["faces"] = static_cast<double>(s.mesh.face_count());
}
BENCHMARK(BM_LabelPatches)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_FitQuadPatch(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  SurfaceFit fit;
  for (auto _ : state) fit = fit_quad_patch(s.mesh, s.labels, s.patch);
  state.counters["patch_vertices"] = static_cast<double>(fit.samples);
  state.counters["control_points"] = fit.surface.count_u * fit.surface.count_v;
  state.counters["max_deviation"] = fit.max_deviation;
  state.counters["rms_deviation"] = fit.rms_deviation;
}
BENCHMARK(BM_FitQuadPatch)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace scanpaint::curves

BENCHMARK_MAIN();
