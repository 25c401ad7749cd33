// Textured meshes on the OpenGL renderer (headless EGL, Mesa llvmpipe: software GL on the CPU): texel
// uploads of dirty rectangles (what texel painting sends per frame) in texels per millisecond, and the frame
// time of a textured mesh against the same mesh untextured.

#include <benchmark/benchmark.h>
#include <epoxy/gl.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "core/subdivide.h"
#include "io/mesh_io.h"
#include "render/gl_renderer.h"
#include "render/gpu_layout.h"
#include "render/headless_context.h"
#include "render/snapshot.h"

namespace scanpaint {
namespace {

// A procedural texture (no file): smooth colour waves.
Texture wave_texture(int size) {
  Texture t;
  t.width = t.height = size;
  t.texels.resize(t.texel_count());
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      t.texels[static_cast<std::size_t>(y) * static_cast<std::size_t>(size) + static_cast<std::size_t>(x)] = {
          static_cast<std::uint8_t>(128 + 100 * std::sin(x * 0.05)), static_cast<std::uint8_t>(128 + 100 * std::cos(y * 0.07)),
          static_cast<std::uint8_t>((x ^ y) & 0xff), 255};
  return t;
}

// The glmark2 bunny subdivided `levels` times, with a cylindrical UV map about +Y (u the angle, v the
// height) and its seam: faces across the angle's wrap get their own UVs there (u + 1), so the vertices on
// the seam have two. A 2048² texture.
const Mesh& textured_bunny(int levels) {
  static std::map<int, Mesh> cache;
  auto it = cache.find(levels);
  if (it != cache.end()) return it->second;
  Mesh base = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  Mesh m = levels ? subdivide_midpoint(base, levels) : base;
  compute_vertex_normals(m);
  m.ensure_colors();
  m.ensure_materials();
  const Aabb box = bounds(m);
  const Vec3f centre = 0.5f * (box.min + box.max);
  m.uvs.resize(m.vertex_count());
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const Vec3f p = m.positions[v] - centre;
    m.uvs[v] = {static_cast<float>(std::atan2(p.z(), p.x()) / (2 * std::numbers::pi) + 0.5),
                (m.positions[v].y() - box.min.y()) / std::max(box.extent().y(), 1e-6f)};
  }
  m.uv_triangles = m.triangles;
  for (Triangle& t : m.uv_triangles) {
    float lo = 1, hi = 0;
    for (const std::uint32_t i : t) {
      lo = std::min(lo, m.uvs[i].x());
      hi = std::max(hi, m.uvs[i].x());
    }
    if (hi - lo <= 0.5f) continue;
    for (std::uint32_t& i : t) {
      if (m.uvs[i].x() >= 0.5f) continue;
      m.uvs.push_back(m.uvs[i] + Vec2f(1, 0));
      i = static_cast<std::uint32_t>(m.uvs.size() - 1);
    }
  }
  m.textures.push_back(wave_texture(2048));
  it = cache.emplace(levels, std::move(m)).first;
  return it->second;
}

render::HeadlessContext& gl_context() {
  static render::HeadlessContext c;
  return c;
}

constexpr int kFrameWidth = 1280, kFrameHeight = 800;

// Full frames (lazy redraw off) of the bunny at 70k and 1.1M triangles, textured (1) or with its UVs and
// texture dropped (0), finished on the GPU (glFinish).
void BM_TexturedFrameTime(benchmark::State& state) {
  gl_context();
  Mesh mesh = textured_bunny(static_cast<int>(state.range(0)));
  if (state.range(1) == 0) {
    mesh.uvs.clear();
    mesh.uv_triangles.clear();
    mesh.textures.clear();
  }
  render::GlRenderer renderer({.offscreen = true, .lazy_redraw = false});
  renderer.upload_mesh(mesh);
  render::SnapshotOptions options;
  options.width = kFrameWidth;
  options.height = kFrameHeight;
  const render::FrameDesc frame = render::frame_for(render::camera_for(mesh, options), kFrameWidth, kFrameHeight);
  for (auto _ : state) {
    renderer.draw(frame, {});
    glFinish();
  }
  state.counters["triangles"] = static_cast<double>(mesh.face_count());
  state.counters["gpu_vertices"] = static_cast<double>(
      state.range(1) ? render::build_gpu_layout(mesh).gpu_vertex_count() : mesh.vertex_count());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TexturedFrameTime)
    ->ArgsProduct({{0, 2}, {0, 1}})
    ->ArgNames({"subdiv", "textured"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A frame's texel upload: 16 rectangles of rect² texels at random places of a size² texture (texel
// painting's dirty tiles), through upload_texels (glTexSubImage2D with the texture's row length), finished
// by glFinish. texels_per_ms: the rate; the texture size should not matter, the rectangles' area should.
void BM_TexelUpload(benchmark::State& state) {
  gl_context();
  const int size = static_cast<int>(state.range(0)), rect = static_cast<int>(state.range(1));
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}};
  mesh.uvs = {{0, 0}, {1, 0}, {0, 1}};
  mesh.uv_triangles = mesh.triangles;
  mesh.textures.push_back(wave_texture(size));
  render::GlRenderer renderer({.offscreen = true});
  renderer.upload_mesh(mesh);
  glFinish();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> place(0, size - rect);
  std::vector<render::TexelRect> rects(16);
  std::uint64_t texels = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (render::TexelRect& r : rects) r = {place(rng), place(rng), rect, rect};
    state.ResumeTiming();
    renderer.upload_texels(mesh, 0, rects);
    glFinish();
    texels += rects.size() * static_cast<std::uint64_t>(rect) * static_cast<std::uint64_t>(rect);
  }
  state.counters["texels_per_frame"] = static_cast<double>(rects.size()) * rect * rect;
  state.counters["texels_per_ms"] = benchmark::Counter(static_cast<double>(texels) / 1000.0, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TexelUpload)
    ->ArgsProduct({{2048, 8192}, {16, 64, 256}})
    ->ArgNames({"texture", "rect"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace
}  // namespace scanpaint

BENCHMARK_MAIN();
