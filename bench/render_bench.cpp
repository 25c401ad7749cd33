// Frame time of the OpenGL renderer on a headless EGL context (Mesa llvmpipe: software GL on the CPU) at
// 70k and 1.1M triangles, a painted frame (one sample, its partial upload, the draw), the bytes the lazy
// redraw uploads per painted sample on a small and a 16x larger mesh, and the lazy redraw's frame time
// against the number of touched triangles at 1.1M and 4.4M triangles (BM_LazyFrame).

#include <benchmark/benchmark.h>
#include <epoxy/gl.h>

#include <array>
#include <map>
#include <memory>
#include <random>

#include "core/subdivide.h"
#include "core/topology.h"
#include "io/mesh_io.h"
#include "paint/canvas.h"
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "render/mesh_sync.h"
#include "render/null_renderer.h"
#include "render/snapshot.h"

namespace scanpaint {
namespace {

const Mesh& bunny(int levels) {
  static std::map<int, Mesh> cache;
  auto it = cache.find(levels);
  if (it == cache.end()) {
    Mesh base = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
    Mesh m = levels ? subdivide_midpoint(base, levels) : base;
    compute_vertex_normals(m);
    m.ensure_colors();
    m.ensure_materials();
    it = cache.emplace(levels, std::move(m)).first;
  }
  return it->second;
}

// Two brushes of a fiftieth of the mesh diagonal in different colours: alternating them makes every sample
// change the vertices it covers, however often the same place is painted.
std::array<paint::Brush, 2> alternating_brushes(const Mesh& mesh, float shrink = 1) {
  std::array<paint::Brush, 2> brushes;
  for (int i = 0; i < 2; ++i) {
    brushes[i].shape.radius = bounds(mesh).diagonal() / 50 / shrink;
    brushes[i].source = std::make_shared<paint::SolidColor>(i ? Rgba8{20, 40, 220, 255} : Rgba8{220, 30, 30, 255});
  }
  return brushes;
}

render::HeadlessContext& context() {
  static render::HeadlessContext c;
  return c;
}

constexpr int kWidth = 1280, kHeight = 800;

// A frame that has finished on the GPU (glFinish), so the time is the whole frame's. Every frame is drawn in
// full (lazy redraw off: the same frame again would be lazy and draw nothing).
void BM_FrameTime(benchmark::State& state) {
  context();
  const Mesh& mesh = bunny(static_cast<int>(state.range(0)));
  render::GlRenderer renderer({.offscreen = true, .lazy_redraw = false});
  renderer.upload_mesh(mesh);
  render::SnapshotOptions options;
  options.width = kWidth;
  options.height = kHeight;
  render::FrameDesc frame = render::frame_for(render::camera_for(mesh, options), kWidth, kHeight);
  frame.wireframe = state.range(1) != 0;
  for (auto _ : state) {
    renderer.draw(frame, {});
    glFinish();
  }
  state.counters["triangles"] = static_cast<double>(mesh.face_count());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrameTime)
    ->ArgsProduct({{0, 2}, {0, 1}})
    ->ArgNames({"subdiv", "wire"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One painted sample per frame: the canvas paints, MeshSync uploads the changed ranges, the frame is drawn.
void BM_PaintedFrame(benchmark::State& state) {
  context();
  Mesh mesh = bunny(static_cast<int>(state.range(0)));
  const auto brushes = alternating_brushes(mesh);
  paint::Canvas canvas(mesh, brushes[0]);
  render::GlRenderer renderer({.offscreen = true});
  render::MeshSync sync;
  sync.flush(renderer, mesh);
  render::SnapshotOptions options;
  options.width = kWidth;
  options.height = kHeight;
  const render::FrameDesc frame = render::frame_for(render::camera_for(mesh, options), kWidth, kHeight);
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::size_t> pick(0, mesh.vertex_count() - 1);
  std::uint64_t bytes = 0, samples = 0;
  for (auto _ : state) {
    canvas.set_brush(brushes[samples % 2]);
    const std::size_t v = pick(rng);
    const auto& changes = canvas.paint(paint::BrushPose::pointing(mesh.positions[v], -mesh.normals[v]));
    sync.mark_vertices(changes.vertices, render::attribute::kColors | render::attribute::kMaterials);
    bytes += sync.flush(renderer, mesh).bytes;
    ++samples;
    canvas.end_stroke();
    renderer.draw(frame, {});
    glFinish();
  }
  state.counters["triangles"] = static_cast<double>(mesh.face_count());
  state.counters["bytes_per_sample"] = static_cast<double>(bytes) / static_cast<double>(samples);
}
BENCHMARK(BM_PaintedFrame)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Patches of about `faces` triangles: from a random seed vertex, whole rings of neighbouring faces until
// their vertices touch that many (a brush dab's shape, however the mesh numbers its vertices).
std::vector<std::vector<std::uint32_t>> touched_patches(const Mesh& mesh, const Csr& vertex_faces,
                                                        std::size_t faces, int count) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::uint32_t> pick(0, static_cast<std::uint32_t>(mesh.vertex_count() - 1));
  std::vector<std::vector<std::uint32_t>> patches;
  std::vector<bool> vertex_in(mesh.vertex_count()), face_in(mesh.face_count());
  for (int p = 0; p < count; ++p) {
    std::vector<std::uint32_t> vertices{pick(rng)}, touched_faces;
    vertex_in[vertices[0]] = true;
    for (std::size_t next = 0; next < vertices.size(); ++next) {
      std::size_t new_faces = 0;
      for (const std::uint32_t f : vertex_faces.row(vertices[next]))
        if (!face_in[f]) ++new_faces;
      if (touched_faces.size() + new_faces > faces) break;
      for (const std::uint32_t f : vertex_faces.row(vertices[next])) {
        if (face_in[f]) continue;
        face_in[f] = true;
        touched_faces.push_back(f);
        for (const std::uint32_t w : mesh.triangles[f])
          if (!vertex_in[w]) {
            vertex_in[w] = true;
            vertices.push_back(w);
          }
      }
    }
    // Keep the vertices whose faces were all counted (painting any other would touch more faces).
    std::vector<std::uint32_t> patch;
    for (const std::uint32_t v : vertices) {
      bool inside = true;
      for (const std::uint32_t f : vertex_faces.row(v)) inside = inside && face_in[f];
      if (inside) patch.push_back(v);
    }
    for (const std::uint32_t v : vertices) vertex_in[v] = false;
    for (const std::uint32_t f : touched_faces) face_in[f] = false;
    patches.push_back(std::move(patch));
  }
  return patches;
}

// Lazy redraw at 1280x800: each frame paints a patch of about `touched` triangles (colour upload of its
// vertices) and draws; touched 0 moves the camera a little every frame, so each frame is a full redraw
// through the kept framebuffer (what a camera move costs with lazy redraw on). glFinish: whole frames.
void BM_LazyFrame(benchmark::State& state) {
  context();
  Mesh mesh = bunny(static_cast<int>(state.range(0)));
  const auto touched = static_cast<std::size_t>(state.range(1));
  render::GlRenderer renderer({.offscreen = true});
  renderer.upload_mesh(mesh);
  render::SnapshotOptions options;
  options.width = kWidth;
  options.height = kHeight;
  render::OrbitCamera camera = render::camera_for(mesh, options);
  const render::FrameDesc frame = render::frame_for(camera, kWidth, kHeight);
  renderer.draw(frame, {});
  glFinish();
  const auto patches = touched ? touched_patches(mesh, build_vertex_faces(mesh), touched, 16)
                               : std::vector<std::vector<std::uint32_t>>{};
  std::uint64_t frames = 0, triangles = 0, lazy = 0;
  for (auto _ : state) {
    if (touched) {
      std::vector<std::uint32_t> vertices = patches[frames % patches.size()];
      const Rgba8 color = frames % 2 ? Rgba8{20, 40, 220, 255} : Rgba8{220, 30, 30, 255};
      for (const std::uint32_t v : vertices) mesh.colors[v] = color;
      const auto ranges = render::coalesce_ranges(vertices, 0);
      renderer.upload_ranges(mesh, ranges, render::attribute::kColors);
      renderer.draw(frame, {});
    } else {
      camera.azimuth_deg += frames % 2 ? -0.5f : 0.5f;
      renderer.draw(render::frame_for(camera, kWidth, kHeight), {});
    }
    glFinish();
    ++frames;
    triangles += renderer.counters().last_triangles;
    lazy += renderer.counters().last_kind == render::FrameKind::lazy ? 1 : 0;
  }
  state.counters["mesh_triangles"] = static_cast<double>(mesh.face_count());
  state.counters["drawn"] = static_cast<double>(triangles) / static_cast<double>(frames);
  state.counters["lazy_share"] = static_cast<double>(lazy) / static_cast<double>(frames);
}
BENCHMARK(BM_LazyFrame)
    ->ArgsProduct({{2, 3}, {0, 100, 1000, 10000, 100000}})
    ->ArgNames({"subdiv", "touched"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Bytes uploaded per painted sample (no GL), on the bunny and on the bunny subdivided twice (16x the
// triangles). With the same brush the finer mesh has about 16x the vertices under it; with a brush a quarter
// the radius (second argument 4) about as many as the coarse one. Either way the bytes follow the vertices
// touched (about 7 bytes each: colour, coefficients and the short gaps merged into ranges), not the mesh.
void BM_UploadBytesPerSample(benchmark::State& state) {
  Mesh mesh = bunny(static_cast<int>(state.range(0)));
  const auto brushes = alternating_brushes(mesh, static_cast<float>(state.range(1)));
  paint::Canvas canvas(mesh, brushes[0]);
  render::NullRenderer renderer;
  render::MeshSync sync;
  sync.flush(renderer, mesh);
  std::mt19937 rng(2);
  std::uniform_int_distribution<std::size_t> pick(0, mesh.vertex_count() - 1);
  std::uint64_t bytes = 0, touched = 0, samples = 0;
  for (auto _ : state) {
    canvas.set_brush(brushes[samples % 2]);
    const std::size_t v = pick(rng);
    const auto& changes = canvas.paint(paint::BrushPose::pointing(mesh.positions[v], -mesh.normals[v]));
    sync.mark_vertices(changes.vertices, render::attribute::kColors | render::attribute::kMaterials);
    const render::FrameUpload up = sync.flush(renderer, mesh);
    bytes += up.bytes;
    touched += up.vertices_touched;
    ++samples;
    canvas.end_stroke();
  }
  state.counters["mesh_vertices"] = static_cast<double>(mesh.vertex_count());
  state.counters["bytes_per_sample"] = static_cast<double>(bytes) / static_cast<double>(samples);
  state.counters["vertices_per_sample"] = static_cast<double>(touched) / static_cast<double>(samples);
  state.counters["bytes_per_vertex"] = touched ? static_cast<double>(bytes) / static_cast<double>(touched) : 0.0;
  state.counters["full_upload_bytes"] = static_cast<double>(render::full_upload_bytes(mesh));
}
BENCHMARK(BM_UploadBytesPerSample)
    ->Args({0, 1})
    ->Args({2, 1})
    ->Args({2, 4})
    ->ArgNames({"subdiv", "shrink"})
    ->Iterations(3000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace scanpaint

BENCHMARK_MAIN();
