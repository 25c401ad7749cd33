// Texel painting (issue 15) per sample: a 1M-triangle height-field scan (707 × 707 quads over the unit
// square, one UV chart filling the texture) with a 2048² or 8192² texture, a sphere brush sized to hold
// about the given number of texels, walking across the surface a quarter radius per sample. Each iteration
// is one sample; strokes end (and are recorded for undo) every 64 samples. Counters: texels painted and
// tested per sample, and the texel map's bytes per stored texel. The map is built once per texture size
// (BM_TexelMapBuild times it).

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <numbers>

#include "texel/texel_canvas.h"

namespace scanpaint::texel {
namespace {

constexpr int kQuads = 707;  // 2 × 707² = 999,698 triangles

float height(float x, float y) { return 0.02f * std::sin(10.0f * x) * std::cos(7.0f * y) + 0.003f * std::sin(90.0f * x + 40.0f * y); }

Mesh scan_mesh(int texture_size) {
  Mesh m;
  const int n = kQuads;
  const float margin = 8.0f / texture_size;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const float x = static_cast<float>(i) / n, y = static_cast<float>(j) / n;
      m.positions.emplace_back(x, y, height(x, y));
      m.uvs.emplace_back(margin + (1.0f - 2.0f * margin) * x, margin + (1.0f - 2.0f * margin) * y);
    }
  const auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  m.uv_triangles = m.triangles;
  Texture t;
  t.width = t.height = texture_size;
  t.texels.assign(t.texel_count(), Rgba8{255, 255, 255, 255});
  m.textures.push_back(std::move(t));
  compute_vertex_normals(m);
  return m;
}

struct Scene {
  Mesh mesh;
  std::unique_ptr<TexelCanvas> canvas;
};

Scene& scene(int texture_size) {
  static std::map<int, std::unique_ptr<Scene>> scenes;
  std::unique_ptr<Scene>& s = scenes[texture_size];
  if (!s) {
    s = std::make_unique<Scene>();
    s->mesh = scan_mesh(texture_size);
    s->canvas = std::make_unique<TexelCanvas>(s->mesh, paint::Brush{});
  }
  return *s;
}

void BM_TexelPaintSample(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const double target_texels = static_cast<double>(state.range(1));
  Scene& s = scene(size);
  TexelCanvas& canvas = *s.canvas;
  // A disc of radius r on the (nearly flat) surface holds pi r² / texel² texels; texel = (1 - margins) / size.
  const float texel = (1.0f - 16.0f / size) / size;
  const float radius = texel * static_cast<float>(std::sqrt(target_texels / std::numbers::pi));
  paint::Brush brush;
  brush.shape.radius = radius;
  brush.filter = {paint::FilterKind::blend, 0.5f};
  canvas.set_brush(brush);
  const float step = 0.25f * radius;
  float x = 0.1f, y = 0.2f;
  int in_stroke = 0;
  double painted = 0, candidates = 0, samples = 0;
  for (auto _ : state) {
    // The tip a fifth of the radius above the surface: the brush meets it in a disc of about the radius.
    canvas.paint(paint::BrushPose::pointing(Vec3f(x, y, height(x, y) + 0.2f * radius), Vec3f(0, 0, -1)));
    const TexelSampleStats& st = canvas.last_stats();
    painted += static_cast<double>(st.in_volume);
    candidates += static_cast<double>(st.candidates);
    samples += 1;
    x += step;
    if (x > 0.9f) {
      x = 0.1f;
      y += 3.0f * radius;
      if (y > 0.9f) y = 0.2f;
    }
    if (++in_stroke == 64) {
      canvas.end_stroke();
      in_stroke = 0;
    }
  }
  canvas.end_stroke();
  state.counters["texels_in_brush"] = painted / samples;  // inside the swept volume (the capsule of a sample)
  state.counters["texels_tested"] = candidates / samples;
  const TexelMap& map = canvas.map();
  state.counters["map_bytes_per_texel"] =
      static_cast<double>(map.memory_bytes()) / static_cast<double>(map.tiles().size() * kTileTexels);
  state.counters["covered_texels"] = static_cast<double>(map.covered_texels());
  state.counters["triangles"] = static_cast<double>(s.mesh.face_count());
}
BENCHMARK(BM_TexelPaintSample)
    ->Args({2048, 20000})
    ->Args({8192, 20000})
    ->Args({8192, 5000})
    ->Args({8192, 80000})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

void BM_TexelMapBuild(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const Mesh mesh = scan_mesh(size);
  std::size_t bytes = 0, stored = 0;
  for (auto _ : state) {
    const TexelMap map = build_texel_map(mesh);
    bytes = map.memory_bytes();
    stored = map.tiles().size() * static_cast<std::size_t>(kTileTexels);
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["map_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["bytes_per_texel"] = static_cast<double>(bytes) / static_cast<double>(stored);
}
BENCHMARK(BM_TexelMapBuild)->Arg(2048)->Arg(8192)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace scanpaint::texel

BENCHMARK_MAIN();
