// The live projector: the GPU frame (undistorted render + distortion pass, render::GlProjectorRenderer) at
// 70k and 1.1M triangles at 1920×1080, and the motion-to-projection error of a moving object with and without
// predicting its sensor's pose to the display time (app::ProjectorOutput, as the painter's projector window
// uses it).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

#include "app/painter.h"
#include "app/projector_output.h"
#include "bench_meshes.h"
#include "io/mesh_io.h"
#include "projector/virtual_projector.h"
#include <epoxy/gl.h>

#include "render/headless_context.h"
#include "render/null_renderer.h"
#include "render/projector_renderer.h"

namespace {

using namespace scanpaint;

// One projector frame of the bunny subdivided `levels` times (0: 70k triangles, 2: 1.1M), painted colours
// changing on 500 vertices a frame (sent as ranges), at 1920×1080 with the lens's distortion. The time is
// the CPU's until glFinish: drawing both passes on llvmpipe.
void BM_ProjectorGpuFrame(benchmark::State& state) {
  render::HeadlessContext context;
  Mesh mesh = bench::subdivided_bunny(static_cast<int>(state.range(0)));
  mesh.ensure_colors();
  projector::VirtualProjectorOptions options;
  const projector::ProjectorModel model = projector::random_projector(mesh, options);
  render::GlProjectorRenderer renderer(model);
  renderer.upload_mesh(mesh);
  std::uint32_t first = 0;
  for (auto _ : state) {
    const render::VertexRange range{first, 500};
    for (std::uint32_t v = first; v < first + 500; ++v) mesh.colors[v].r ^= 0x40;
    renderer.upload_ranges(mesh, std::span<const render::VertexRange>(&range, 1), render::attribute::kColors);
    first = (first + 500) % static_cast<std::uint32_t>(mesh.vertex_count() - 500);
    renderer.draw_object(Similarity{});
    glFinish();
  }
  state.counters["triangles"] = static_cast<double>(mesh.face_count());
  state.counters["undistorted_px"] = static_cast<double>(renderer.view().undistorted_width()) * renderer.view().undistorted_height();
}

// The object (the bunny, 15.6 cm across, tracker in metres) on a circle of radius 10 cm at 0.5 m/s, turning
// about its own vertical at the same angular rate, its sensor sampled at 120 Hz. Each sample arrives `age`
// after it was taken; a frame is shown one frame period (16.7 ms) after it is drawn, and drawn at a random
// moment between samples. Error: over the object's vertices, the distance (mm) and projector pixels between
// where the projector puts each vertex and where the vertex truly is at the display time.
// Arguments: predict (0/1), sample age in ms, Fastrak noise on the sensor (0/1).
void BM_ProjectionLatencyError(benchmark::State& state) {
  const bool predict = state.range(0) != 0;
  const double age_s = static_cast<double>(state.range(1)) * 1e-3;
  const bool noisy = state.range(2) != 0;
  static const Mesh bunny = [] {
    Mesh m = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
    const Aabb box = bounds(m);
    const Vec3f centre = 0.5f * (box.min + box.max);
    const float metres_per_unit = 0.155699f / box.extent().x();
    for (Vec3f& p : m.positions) p = (p - centre) * metres_per_unit;
    return m;
  }();
  render::NullRenderer renderer;
  app::Painter painter(renderer);
  painter.document().session_options.journal.sync = false;
  const auto dir = std::filesystem::temp_directory_path() / "scanpaint-bench-projector-latency";
  std::filesystem::create_directories(dir);
  if (!painter.document().set_mesh(bunny, dir / "bunny.ply")) {
    state.SkipWithError("cannot make the project");
    return;
  }
  painter.document().set_registration(Similarity{});  // the tracker frame is the mesh frame at the anchor
  painter.stylus().set_tracker_stations(1, 2);
  app::ProjectorOutput output(painter.document(), painter.stylus(), painter.messages());
  output.predict = predict;
  output.device_latency_s = age_s;  // what the device's own latency estimate says
  projector::VirtualProjectorOptions options;
  const projector::ProjectorModel model = projector::random_projector(bunny, options);

  const double speed = 0.5, radius = 0.1, omega = speed / radius;
  const auto object_at = [&](double t) {
    tracking::RigidPose pose;
    pose.position = Eigen::Vector3d(radius * std::cos(omega * t) - radius, radius * std::sin(omega * t), 0);
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(omega * t, Eigen::Vector3d::UnitZ()));
    return pose;
  };
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, noisy ? 0.03 * 0.0254 / std::sqrt(3.0) : 0.0);
  std::uniform_real_distribution<double> phase(0.0, 1.0);
  const auto origin = std::chrono::steady_clock::now();
  const auto at = [&](double t) {
    return origin + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t));
  };
  const double period = 1.0 / 120, frame = 1.0 / 60;
  std::vector<double> mm, px;
  int k = 0;
  const auto feed = [&](int i) {
    tracking::PoseSample s;
    s.t_s = i * period;
    s.station = 2;
    const tracking::RigidPose pose = object_at(s.t_s);
    s.position = pose.position;
    if (i > 0) s.position += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));  // the anchor exact
    s.orientation = pose.orientation;
    s.received = at(s.t_s + age_s);
    painter.stylus().tracker_samples(std::span<const tracking::PoseSample>(&s, 1));
    output.placement(s.received);  // the window asks every frame; the predictor sees each sample
  };
  for (; k < 30; ++k) feed(k);  // anchored at the first sample, at rest in the mesh frame
  const tracking::RigidPose anchor = object_at(0);
  for (auto _ : state) {
    feed(k);
    // Drawn at a moment after this sample arrived, shown a frame later.
    const double drawn = k * period + age_s + phase(rng) * period;
    const double shown = drawn + frame;
    ++k;
    const auto placed = output.placement(at(shown));
    if (!placed) continue;
    const Similarity tracker_from_mesh = placed->mesh_from_tracker.inverse();
    const tracking::RigidPose truth = object_at(shown);
    double worst_mm = 0, worst_px = 0;
    for (std::size_t v = 0; v < bunny.vertex_count(); v += 97) {
      const Eigen::Vector3d m = bunny.positions[v].cast<double>();
      const Eigen::Vector3d there = truth.apply(anchor.inverse().apply(m));
      const Eigen::Vector3d drawn_at = tracker_from_mesh.apply(m);
      worst_mm = std::max(worst_mm, 1000 * (drawn_at - there).norm());
      const auto a = model.project(there), b = model.project(drawn_at);
      if (a && b) worst_px = std::max(worst_px, (*a - *b).norm());
    }
    mm.push_back(worst_mm);
    px.push_back(worst_px);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() / 2];
  };
  const auto p95 = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() * 95 / 100];
  };
  state.counters["median_mm"] = median(mm);
  state.counters["p95_mm"] = p95(mm);
  state.counters["median_px"] = median(px);
  state.counters["p95_px"] = p95(px);
  std::filesystem::remove_all(dir);
}

}  // namespace

BENCHMARK(BM_ProjectorGpuFrame)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ProjectionLatencyError)->ArgsProduct({{0, 1}, {10, 30}, {0, 1}})->Iterations(600);

BENCHMARK_MAIN();
