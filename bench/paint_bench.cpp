// The paint engine per sample, on the glmark2 bunny subdivided to 1.1M (level 2) and 17.8M (level 4)
// triangles: a slow sphere stroke painting about 2,000 vertices per sample, the same with `visible`
// occlusion and with flood fill, fast strokes, cylinder and cone sweeps, textured brushes and the
// displacement brush (both also on the unsubdivided bunny, level 0), and the undo memory per painted
// vertex. Each iteration is one sample of a stroke that wanders over the surface; per-sample times are
// reported as counters (median_ms, p99_ms) besides Google Benchmark's mean.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "core/subdivide.h"
#include "core/voxel_hash.h"
#include "io/mesh_io.h"
#include "paint/canvas.h"
#include "paint/image_texture.h"
#include "paint/solid_texture.h"
#include "spatial/surface_query.h"

namespace scanpaint::paint {
namespace {

constexpr std::size_t kTargetVerticesPerSample = 2000;

struct Scene {
  Mesh mesh;                    // white, with normals
  float radius = 0;             // a sphere of this radius holds about kTargetVerticesPerSample vertices
  std::vector<BrushPose> path;  // hovering samples a quarter radius apart, pointing into the surface
};

// A walk over the surface: step along a fixed heading projected onto the tangent plane, snap to the nearest
// vertex, hover a little above it.
std::vector<BrushPose> surface_walk(const Mesh& mesh, const VoxelHash& hash, std::uint32_t start, float step,
                                    float hover, std::size_t samples) {
  std::vector<BrushPose> path;
  std::uint32_t v = start;
  Vec3f heading = mesh.normals[v].unitOrthogonal();
  for (std::size_t i = 0; i < samples; ++i) {
    const Vec3f n = mesh.normals[v];
    path.push_back(BrushPose::pointing(mesh.positions[v] + hover * n, -n));
    Vec3f tangent = heading - n * n.dot(heading);
    if (tangent.norm() < 1e-3f) tangent = n.unitOrthogonal();
    heading = tangent.normalized();
    const Vec3f target = mesh.positions[v] + step * heading;
    if (const auto next = hash.nearest(target, 4 * step); next && *next != v)
      v = *next;
    else
      heading = heading.cross(n).normalized();  // stuck at an edge of the scan: turn
  }
  return path;
}

const Scene& scene(int levels) {
  static std::map<int, std::unique_ptr<Scene>> cache;
  auto& slot = cache[levels];
  if (!slot) {
    slot = std::make_unique<Scene>();
    Mesh base = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
    slot->mesh = subdivide_midpoint(base, levels);
    Mesh& m = slot->mesh;
    if (!m.has_normals()) compute_vertex_normals(m);
    m.colors.assign(m.vertex_count(), Rgba8{255, 255, 255, 255});
    const VoxelHash hash(m.positions, VoxelHash::suggest_voxel_size(m));
    // The radius holding the target count around a vertex on the bunny's back, by bisection.
    const std::uint32_t centre = static_cast<std::uint32_t>(base.vertex_count() / 3);
    float lo = 0, hi = 0.2f * bounds(m).diagonal();
    std::vector<std::uint32_t> found;
    for (int i = 0; i < 40; ++i) {
      const float mid = 0.5f * (lo + hi);
      found.clear();
      hash.query_radius(m.positions[centre], mid, found);
      (found.size() < kTargetVerticesPerSample ? lo : hi) = mid;
    }
    slot->radius = hi;
    slot->path = surface_walk(m, hash, centre, 0.25f * slot->radius, 0.3f * slot->radius, 4000);
  }
  return *slot;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

// Paints `path` sample by sample (a new stroke every `stroke_samples`), one sample per iteration.
void run_stroke(benchmark::State& state, const Scene& s, const Brush& brush, std::size_t stride,
                std::size_t stroke_samples = 400, const CanvasOptions& options = {}) {
  Mesh mesh = s.mesh;
  Canvas canvas(mesh, brush, options);
  std::vector<double> ms;
  ms.reserve(1 << 16);
  std::size_t i = 0, in_stroke = 0, in_volume = 0, changed = 0, samples = 0, candidates = 0, substeps = 0, rays = 0,
              splits = 0, occlusion_faces = 0, occlusion_built = 0;
  for (auto _ : state) {
    if (in_stroke == stroke_samples) {
      state.PauseTiming();
      canvas.end_stroke();
      in_stroke = 0;
      state.ResumeTiming();
    }
    const BrushPose& pose = s.path[i];
    i = (i + stride) % s.path.size();
    const auto t0 = std::chrono::steady_clock::now();
    const ChangeSet& c = canvas.paint(pose);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(c.vertices.data());
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    ++in_stroke;
    ++samples;
    in_volume += canvas.last_stats().in_volume;
    changed += canvas.last_stats().changed;
    candidates += canvas.last_stats().candidates;
    substeps += static_cast<std::size_t>(canvas.last_stats().substeps);
    rays += canvas.last_stats().rays;
    splits += canvas.last_stats().splits;
    occlusion_faces += canvas.last_stats().occlusion_faces;
    occlusion_built += canvas.last_stats().occlusion_built;
  }
  state.counters["median_ms"] = percentile(ms, 0.5);
  state.counters["p99_ms"] = percentile(ms, 0.99);
  state.counters["in_volume"] = static_cast<double>(in_volume) / static_cast<double>(samples);
  state.counters["changed"] = static_cast<double>(changed) / static_cast<double>(samples);
  state.counters["candidates"] = static_cast<double>(candidates) / static_cast<double>(samples);
  state.counters["substeps"] = static_cast<double>(substeps) / static_cast<double>(samples);
  state.counters["rays"] = static_cast<double>(rays) / static_cast<double>(samples);
  state.counters["triangles"] = static_cast<double>(mesh.face_count());
  state.counters["splits"] = static_cast<double>(splits) / static_cast<double>(samples);
  if (occlusion_faces > 0) {
    state.counters["occlusion_faces"] = static_cast<double>(occlusion_faces) / static_cast<double>(samples);
    state.counters["occlusion_built"] = static_cast<double>(occlusion_built) / static_cast<double>(samples);
  }
}

Brush sphere(float radius, Fill fill, Occlusion occlusion) {
  Brush b;
  b.shape.radius = radius;
  b.fill = fill;
  b.occlusion = occlusion;
  return b;
}

void BM_SphereStroke(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  run_stroke(state, s, sphere(s.radius, Fill::volume, Occlusion::facing), 1);
}
BENCHMARK(BM_SphereStroke)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(3000);

void BM_SphereStrokeVisible(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  run_stroke(state, s, sphere(s.radius, Fill::volume, Occlusion::visible), 1);
}
BENCHMARK(BM_SphereStrokeVisible)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(3000);

void BM_SphereStrokeFlood(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  run_stroke(state, s, sphere(s.radius, Fill::flood, Occlusion::facing), 1);
}
BENCHMARK(BM_SphereStrokeFlood)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(3000);

// Samples twelve path steps (three radii) apart: the capsule between them is long.
void BM_SphereStrokeFast(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  run_stroke(state, s, sphere(s.radius, Fill::volume, Occlusion::facing), 12, 50);
}
BENCHMARK(BM_SphereStrokeFast)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(1000);

// The same with visible occlusion: most vertices are new to the stroke, so most need a ray.
void BM_SphereStrokeFastVisible(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  run_stroke(state, s, sphere(s.radius, Fill::volume, Occlusion::visible), 12, 50);
}
BENCHMARK(BM_SphereStrokeFastVisible)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(1000);

void BM_CylinderStroke(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  Brush b = sphere(0, Fill::volume, Occlusion::facing);
  b.shape = {BrushShapeKind::cylinder, 0.7f * s.radius, 1.4f * s.radius, 0, 0};
  run_stroke(state, s, b, 1);
}
BENCHMARK(BM_CylinderStroke)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(2000);

void BM_ConeStroke(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  Brush b = sphere(0, Fill::volume, Occlusion::facing);
  b.shape = {BrushShapeKind::cone, 0, 0, 30.0f, 2.0f * s.radius};
  // The cone's apex is the tip: start it a little farther from the surface.
  run_stroke(state, s, b, 1);
}
BENCHMARK(BM_ConeStroke)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(2000);

// The slow sphere stroke with a textured brush: solid colour (the baseline), checkerboard, marble, and a
// 512 x 512 image projected from a tiled plane. The texture is evaluated for each vertex whose alpha the
// sample raises (the vertices new to the stroke, with the over filter).
std::shared_ptr<const ColorSource> bench_texture(int kind, const Scene& s) {
  const Aabb box = bounds(s.mesh);
  if (kind == 1 || kind == 2) {
    SolidTextureOptions o;
    o.pattern = kind == 1 ? SolidPattern::checker : SolidPattern::marble;
    o.scale = kind == 1 ? 0.25f * s.radius : 0.5f * s.radius;
    o.offset = box.min;
    o.colors = {Rgba8{20, 40, 200, 255}, Rgba8{230, 180, 30, 255}};
    return std::make_shared<SolidTexture>(o);
  }
  if (kind == 3) {
    auto image = std::make_shared<io::ImageRgba8>();
    image->width = image->height = 512;
    for (int y = 0; y < 512; ++y)
      for (int x = 0; x < 512; ++x)
        image->pixels.push_back({static_cast<std::uint8_t>(x / 2), static_cast<std::uint8_t>(y / 2),
                                 static_cast<std::uint8_t>((x ^ y) & 255), 255});
    ImageTextureOptions o;
    o.plane.origin = 0.5f * (box.min + box.max);
    o.plane.rotation = Eigen::Quaternionf(Eigen::AngleAxisf(0.4f, Vec3f(1, 1, 0).normalized()));
    o.plane.width = o.plane.height = 0.5f * box.diagonal();
    o.wrap = TextureWrap::tile;
    return std::make_shared<ImageTexture>(image, o);
  }
  return std::make_shared<SolidColor>(Rgba8{255, 0, 0, 255});
}

// The same brush in mesh units on both meshes: that of the 1.1M scene (about 2,000 vertices there, 125 on the
// unsubdivided bunny), walking the coarse bunny in the same steps.
const Scene& textured_scene(int levels) {
  if (levels == 2) return scene(2);
  static std::map<int, std::unique_ptr<Scene>> cache;
  auto& slot = cache[levels];
  if (!slot) {
    const Scene& base = scene(levels);
    slot = std::make_unique<Scene>();
    slot->mesh = base.mesh;
    slot->radius = scene(2).radius;
    const VoxelHash hash(slot->mesh.positions, VoxelHash::suggest_voxel_size(slot->mesh));
    const auto centre = static_cast<std::uint32_t>(slot->mesh.vertex_count() / 3);
    slot->path = surface_walk(slot->mesh, hash, centre, 0.25f * slot->radius, 0.3f * slot->radius, 4000);
  }
  return *slot;
}

void BM_TexturedStroke(benchmark::State& state) {
  const Scene& s = textured_scene(static_cast<int>(state.range(0)));
  Brush b = sphere(s.radius, Fill::volume, Occlusion::facing);
  b.source = bench_texture(static_cast<int>(state.range(1)), s);
  run_stroke(state, s, b, 1);
}
BENCHMARK(BM_TexturedStroke)
    ->ArgNames({"levels", "texture"})
    ->ArgsProduct({{0, 2}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(3000);

// The texture alone: color_at over the vertices of one brush-sized patch, per vertex.
void BM_TextureColorAt(benchmark::State& state) {
  const Scene& s = scene(0);
  const std::shared_ptr<const ColorSource> texture = bench_texture(static_cast<int>(state.range(0)), s);
  const std::vector<Vec3f>& positions = s.mesh.positions;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(texture->color_at(static_cast<std::uint32_t>(i), positions[i]));
    i = i + 1 == positions.size() ? 0 : i + 1;
  }
}
BENCHMARK(BM_TextureColorAt)->ArgName("texture")->DenseRange(0, 3)->Unit(benchmark::kNanosecond);

// Not a timing: undo bytes per painted vertex after strokes of the slow sphere path.
// The displacement brush: the same slow walk pulling the surface out by a fiftieth of the radius per sample
// (smooth falloff), edges split past twice the mean edge length. Arg: subdivision levels (0: the bunny).
Brush displace_brush(const Scene& s, bool glue) {
  Brush b = sphere(s.radius, Fill::volume, Occlusion::facing);
  b.filter.kind = FilterKind::distance;
  b.filter.falloff = Falloff::smooth;
  b.filter.alpha = 1.0f;
  const float mean_edge = VoxelHash::suggest_voxel_size(s.mesh) / 2.5f;
  b.displace = Displacement{0.02f * s.radius, 1, 2.0f * mean_edge};
  b.glue = glue;
  return b;
}

void BM_DisplaceStroke(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  run_stroke(state, s, displace_brush(s, false), 1);
}
BENCHMARK(BM_DisplaceStroke)->Arg(0)->Arg(2)->Unit(benchmark::kMicrosecond)->Iterations(3000);

// The same with glue: the ray index (overlay BVH) is brought up to date before every sample.
void BM_DisplaceStrokeGlue(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  run_stroke(state, s, displace_brush(s, true), 1);
}
BENCHMARK(BM_DisplaceStrokeGlue)->Arg(0)->Arg(2)->Unit(benchmark::kMicrosecond)->Iterations(3000);

// The same with `visible` occlusion: Arg 1 is 1 for the rays against the local occlusion index of the stroke
// (the faces near the brush, kept, refitted and grown from sample to sample: the default), 0 for the rays
// against the whole mesh's ray index (its overlay of changed faces committed before each sample).
void BM_DisplaceStrokeVisible(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  Brush brush = displace_brush(s, false);
  brush.occlusion = Occlusion::visible;
  CanvasOptions options;
  options.local_displacement_occlusion = state.range(1) != 0;
  run_stroke(state, s, brush, 1, 400, options);
}
BENCHMARK(BM_DisplaceStrokeVisible)
    ->Args({0, 1})
    ->Args({2, 1})
    ->Args({0, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(3000);

// The visible test's rays alone, as the displacement brush casts them at 1.1M triangles: from the tip of the walk's
// first pose to every vertex of the brush (about 2,000), against a local occlusion index of every face with a
// corner within two radii (blocks one radius wide, as the canvas cuts them). Arg 0: one rtcOccluded1 a ray and
// block (LocalOcclusionIndex::occluded); 1: the batch in packets of 16 (occluded_batch). Per iteration: every ray.
void BM_LocalOcclusionRays(benchmark::State& state) {
  const Scene& s = scene(2);
  const Mesh& mesh = s.mesh;
  const Vec3f tip = s.path[0].tip;
  const VoxelHash hash(mesh.positions, VoxelHash::suggest_voxel_size(mesh));
  std::vector<std::uint32_t> targets, near_vertices;
  hash.query_radius(tip, s.radius, targets);
  hash.query_radius(tip, 2.0f * s.radius, near_vertices);
  std::vector<std::uint8_t> near(mesh.vertex_count(), 0);
  for (const std::uint32_t v : near_vertices) near[v] = 1;
  std::vector<std::uint32_t> faces;
  for (std::uint32_t f = 0; f < mesh.face_count(); ++f) {
    const Triangle& t = mesh.triangles[f];
    if (near[t[0]] || near[t[1]] || near[t[2]]) faces.push_back(f);
  }
  spatial::LocalOcclusionIndex index;
  index.set_block_size(s.radius);
  index.add_blocks(mesh, faces);
  index.commit(mesh);
  Aabb box;
  box.extend(tip);
  for (const std::uint32_t v : targets) box.extend(mesh.positions[v]);
  index.focus(box);
  const float epsilon = 0.25f * VoxelHash::suggest_voxel_size(mesh) / 2.5f;
  std::vector<std::uint8_t> blocked(targets.size());
  const bool batch = state.range(0) != 0;
  for (auto _ : state) {
    if (batch) {
      index.begin_batch();
      for (const std::uint32_t v : targets) index.add_segment(tip, mesh.positions[v]);
      index.occluded_batch(epsilon, blocked);
    } else {
      for (std::size_t i = 0; i < targets.size(); ++i)
        blocked[i] = index.occluded(tip, mesh.positions[targets[i]], epsilon) ? 1 : 0;
    }
    benchmark::DoNotOptimize(blocked.data());
  }
  std::size_t hidden = 0;
  for (const std::uint8_t b : blocked) hidden += b;
  state.counters["rays"] = static_cast<double>(targets.size());
  state.counters["blocked"] = static_cast<double>(hidden);
  state.counters["faces"] = static_cast<double>(faces.size());
  state.counters["blocks"] = static_cast<double>(index.block_count());
}
BENCHMARK(BM_LocalOcclusionRays)->ArgName("batch")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_UndoMemoryPerPaintedVertex(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  Mesh mesh = s.mesh;
  Canvas canvas(mesh, sphere(s.radius, Fill::volume, Occlusion::facing));
  std::size_t painted = 0;
  for (auto _ : state) {
    for (int stroke = 0; stroke < 4; ++stroke) {
      canvas.begin_stroke();
      for (std::size_t i = 0; i < 400; ++i) canvas.paint(s.path[static_cast<std::size_t>(stroke) * 400 + i]);
      canvas.end_stroke();
    }
  }
  for (const Rgba8& c : mesh.colors) painted += c != Rgba8{255, 255, 255, 255};
  state.counters["undo_bytes"] = static_cast<double>(canvas.history().memory_bytes());
  state.counters["painted_vertices"] = static_cast<double>(painted);
  state.counters["undo_B_per_painted_vertex"] =
      static_cast<double>(canvas.history().memory_bytes()) / static_cast<double>(std::max<std::size_t>(painted, 1));
  state.counters["canvas_B_per_vertex"] =
      static_cast<double>(canvas.memory_bytes()) / static_cast<double>(mesh.vertex_count());
}
BENCHMARK(BM_UndoMemoryPerPaintedVertex)->Arg(2)->Arg(4)->Iterations(1)->Unit(benchmark::kMillisecond);

// Building the canvas index (topology, voxel hash), once per mesh; with visible occlusion also Embree's BVH.
void BM_CanvasBuild(benchmark::State& state) {
  const Scene& s = scene(static_cast<int>(state.range(0)));
  const Occlusion occlusion = state.range(1) ? Occlusion::visible : Occlusion::facing;
  for (auto _ : state) {
    Mesh mesh = s.mesh;
    Canvas canvas(mesh, sphere(s.radius, Fill::volume, occlusion));
    benchmark::DoNotOptimize(canvas.voxel_size());
  }
}
BENCHMARK(BM_CanvasBuild)
    ->Args({2, 0})
    ->Args({2, 1})
    ->Args({4, 0})
    ->Args({4, 1})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace scanpaint::paint

BENCHMARK_MAIN();
