// Projector calibration accuracy against the hidden virtual projector, by touch count and tracker noise;
// the calibration's run time; and, with the renderer, the projector view's frame time at 70k triangles.
// The accuracy figures are counters (px_vs_truth: RMS over the lit spots of the distance between where the
// hidden and the calibrated projector put them; mm: the calibration's own rms_mm; median over 10 seeds).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "io/mesh_io.h"
#include "projector/calibration.h"
#include "projector/virtual_projector.h"
#include "projector_scene.h"
#ifdef SCANPAINT_BENCH_PROJECTOR_VIEW
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "render/projector_view.h"
#endif

namespace {

using namespace scanpaint;
using namespace scanpaint::projector;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

//! The glmark2 bunny at the Stanford bunny's size (15.6 cm across), in tracker inches.
Mesh bunny_in_inches() {
  Mesh mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  const Aabb box = bounds(mesh);
  const float inches_per_unit = 15.5699f / 2.54f / box.extent().x();
  for (Vec3f& p : mesh.positions) p *= inches_per_unit;
  return mesh;
}

// Arguments: touches, noise in thousandths of an inch (RMS 3-D), scene (0: the tabletop with a wall behind,
// 1: the bunny alone, 2: the bunny with a wall behind).
void BM_CalibrationError(benchmark::State& state) {
  const auto touches = static_cast<std::size_t>(state.range(0));
  const double noise = state.range(1) / 1000.0;
  const int scene_kind = static_cast<int>(state.range(2));
  static const Mesh tabletop = test::tabletop_scene();
  static const Mesh bunny = bunny_in_inches();
  std::vector<double> px, mm, rms;
  std::size_t failures = 0;
  for (auto _ : state) {
    px.clear();
    mm.clear();
    rms.clear();
    failures = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      Mesh scene = scene_kind == 0 ? tabletop : bunny;
      VirtualProjectorOptions options;
      options.seed = seed;
      if (scene_kind == 0) options.above = Eigen::Vector3d::UnitZ();
      const ProjectorModel truth = random_projector(scene, options);
      if (scene_kind != 1) add_backdrop(scene, truth);
      TouchOptions touch_options;
      touch_options.count = touches;
      touch_options.noise = noise;
      touch_options.seed = seed;
      const VirtualTouches v = virtual_touches(scene, truth, touch_options);
      try {
        const CalibrationResult r = calibrate_projector(v.touches, truth.width, truth.height);
        px.push_back(reprojection_difference_px(truth, r.model, v.lit_points));
        mm.push_back(r.rms_mm);
        rms.push_back(r.rms_px);
      } catch (const std::exception&) {
        ++failures;
      }
    }
  }
  state.counters["px_vs_truth"] = median(px);
  state.counters["px_vs_truth_max"] = px.empty() ? NAN : *std::max_element(px.begin(), px.end());
  state.counters["rms_px"] = median(rms);
  state.counters["rms_mm"] = median(mm);
  state.counters["refused"] = static_cast<double>(failures);
}
BENCHMARK(BM_CalibrationError)
    ->ArgsProduct({{8, 12, 20, 40}, {0, 10, 30, 60}, {0}})
    ->ArgsProduct({{20, 40}, {30}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

#ifdef SCANPAINT_BENCH_PROJECTOR_VIEW
// The projector view of the 70k-triangle bunny at 1920×1080: draw undistorted, read back, remap.
void BM_ProjectorViewFrame(benchmark::State& state) {
  render::HeadlessContext context;
  render::GlRenderer renderer(render::GlRendererOptions{.offscreen = true});
  Mesh mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  mesh.ensure_colors();
  VirtualProjectorOptions options;
  const ProjectorModel model = random_projector(mesh, options);
  const render::ProjectorView view(model);
  mesh.materials.assign(mesh.positions.size(), Material{0, 1});
  renderer.upload_mesh(mesh);
  const render::FrameDesc frame = view.undistorted_frame(mesh, Similarity{});
  for (auto _ : state) {
    renderer.draw(frame, {});
    const render::RgbaImage image = view.distort(renderer.read_pixels());
    benchmark::DoNotOptimize(image.pixels.data());
  }
  state.counters["triangles"] = static_cast<double>(mesh.face_count());
}
BENCHMARK(BM_ProjectorViewFrame)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

BENCHMARK_MAIN();
