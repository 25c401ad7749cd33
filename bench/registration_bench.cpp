// Registration on issue 3's case: the bunny (bun_zipper from ../shared/data when present, else glmark2's
// bunny scaled to the same size) in a hidden similarity frame, 3,000 area-uniform samples with 0.03 in
// noise (see tests/registration/synthetic_case.h for the noise convention), 2% lifted, four pairs with
// 0.1 in error. Counters report the accuracy of the result besides the time.
//
// Also the SurfaceQuery primitives the paint engine relies on: closest point near the surface, rays, and
// batched occlusion from one point.

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <filesystem>
#include <memory>
#include <random>

#include "core/sampling.h"
#include "core/subdivide.h"
#include "io/mesh_io.h"
#include "registration/coarse_alignment.h"
#include "registration/horn.h"
#include "registration/icp.h"
#include "registration/register.h"
#include "synthetic_case.h"

namespace scanpaint {
namespace {

struct Bunny {
  Mesh mesh;
  std::string name;
};

const Bunny& bunny() {
  static const Bunny b = [] {
    Bunny out;
    const std::filesystem::path shared = SCANPAINT_SOURCE_DIR "/../shared/data/stanford-bunny.obj";
    if (std::filesystem::exists(shared)) {
      out.mesh = io::read_mesh(shared);
      out.mesh.units = LengthUnit::m;
      out.name = "bun_zipper";
    } else {
      out.mesh = test::glmark2_bunny_in_metres("/usr/share/glmark2/models/bunny.obj");
      out.name = "glmark2 bunny";
    }
    return out;
  }();
  return b;
}

const registration::Registrar& registrar() {
  static const registration::Registrar r(bunny().mesh);
  return r;
}

const test::SyntheticCase& the_case(std::uint64_t seed = 7) {
  static std::map<std::uint64_t, test::SyntheticCase> cases;
  auto it = cases.find(seed);
  if (it == cases.end())
    it = cases.emplace(seed, test::make_synthetic_case(bunny().mesh, test::random_rotation(seed), seed)).first;
  return it->second;
}

Similarity from_pairs(const test::SyntheticCase& c) {
  std::vector<Vec3d> tracker, mesh;
  for (const registration::CorrespondencePair& p : c.pairs) {
    tracker.push_back(p.tracker);
    mesh.push_back(p.mesh);
  }
  return registration::horn_similarity(tracker, mesh);
}

void report_error(benchmark::State& state, const test::SyntheticCase& c, const Similarity& estimate) {
  const test::RegistrationError e = test::registration_error(c, estimate);
  state.counters["rot_deg"] = e.rotation_deg;
  state.counters["scale_pct"] = 100.0 * e.scale_relative;
  state.counters["disp_pct_diag"] = 100.0 * e.mean_displacement_relative;
  state.SetLabel(bunny().name);
}

void BM_RegistrarBuild(benchmark::State& state) {
  for (auto _ : state) {
    const registration::Registrar r(bunny().mesh);
    benchmark::DoNotOptimize(r.diagonal());
  }
  state.SetLabel(bunny().name + ", " + std::to_string(bunny().mesh.face_count()) + " triangles");
}
BENCHMARK(BM_RegistrarBuild)->Unit(benchmark::kMillisecond);

void BM_HornFourPairs(benchmark::State& state) {
  const test::SyntheticCase& c = the_case();
  Similarity s;
  for (auto _ : state) benchmark::DoNotOptimize(s = from_pairs(c));
  report_error(state, c, s);
}
BENCHMARK(BM_HornFourPairs);

// ICP from Horn's transform of the four pairs, all 3,000 samples; the Registrar is built once.
void BM_IcpFromPairs(benchmark::State& state) {
  const test::SyntheticCase& c = the_case();
  const Similarity start = from_pairs(c);
  registration::IcpOptions options;
  options.parallel = state.range(0) != 0;
  registration::IcpResult r;
  for (auto _ : state) r = registrar().icp(c.samples_tracker, start, options);
  report_error(state, c, r.mesh_from_tracker);
  state.counters["iterations"] = r.iterations;
  state.counters["converged"] = r.converged;
}
BENCHMARK(BM_IcpFromPairs)->Arg(1)->Arg(0)->ArgName("threads2")->Unit(benchmark::kMillisecond);

void BM_IcpPointToPoint(benchmark::State& state) {
  const test::SyntheticCase& c = the_case();
  const Similarity start = from_pairs(c);
  registration::IcpOptions options;
  options.metric = registration::IcpMetric::point_to_point;
  options.convergence.max_iterations = 300;
  registration::IcpResult r;
  for (auto _ : state) r = registrar().icp(c.samples_tracker, start, options);
  report_error(state, c, r.mesh_from_tracker);
  state.counters["iterations"] = r.iterations;
}
BENCHMARK(BM_IcpPointToPoint)->Unit(benchmark::kMillisecond);

// Automatic coarse alignment from the samples alone (units known), then the final ICP.
void BM_AutoCoarse(benchmark::State& state) {
  const test::SyntheticCase& c = the_case();
  registration::CoarseOptions options;
  options.expected_noise_tracker = 0.03;
  registration::CoarseResult r;
  for (auto _ : state) r = registration::coarse_align(registrar(), c.samples_tracker, 0.0254, options);
  registration::IcpOptions final_icp;
  final_icp.estimate_scale = false;
  report_error(state, c, registrar().icp(c.samples_tracker, r.mesh_from_tracker, final_icp).mesh_from_tracker);
  state.counters["confidence"] = r.confidence;
}
BENCHMARK(BM_AutoCoarse)->Unit(benchmark::kMillisecond);

// The whole `register` pipeline without pairs (coarse + ICP), over several hidden rotations.
void BM_RegisterAuto(benchmark::State& state) {
  const test::SyntheticCase& c = the_case(static_cast<std::uint64_t>(state.range(0)));
  registration::RegisterOptions options;
  options.mesh_units = LengthUnit::m;
  registration::RegistrationRecord r;
  for (auto _ : state) r = registration::register_samples(registrar(), c.samples_tracker, {}, options);
  report_error(state, c, r.mesh_from_tracker);
  state.counters["confidence"] = r.confidence.value_or(0.0);
}
BENCHMARK(BM_RegisterAuto)->Arg(7)->Arg(8)->Arg(9)->ArgName("seed")->Unit(benchmark::kMillisecond);

// Automatic alignment (coarse search + the final ICP, as register() runs them) against the bunny
// subdivided 0→4 `levels` times (69k, 278k, 1.1M, 4.4M, 17.8M triangles), with the same 3,000 samples: the
// search, polish included, runs on the fixed-size surface summary, so only the final ICP touches the
// triangles, through the logarithmic closest-point query. The Registrar (BVH and summary: once per mesh)
// is built outside the timed loop; its build time is reported as a counter.
struct Subdivided {
  Mesh mesh;
  std::unique_ptr<registration::Registrar> registrar;
  double build_ms = 0;
};

const Subdivided& subdivided(int levels) {
  static std::map<int, std::unique_ptr<Subdivided>> meshes;
  auto& slot = meshes[levels];
  if (!slot) {
    meshes.clear();  // one large mesh in memory at a time
    auto& fresh = meshes[levels];
    fresh = std::make_unique<Subdivided>();
    fresh->mesh = subdivide_midpoint(bunny().mesh, levels);
    const auto t0 = std::chrono::steady_clock::now();
    fresh->registrar = std::make_unique<registration::Registrar>(fresh->mesh);
    fresh->build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return *fresh;
  }
  return *slot;
}

void BM_AutoAlignMeshSize(benchmark::State& state) {
  const Subdivided& s = subdivided(static_cast<int>(state.range(0)));
  const test::SyntheticCase& c = the_case();
  registration::CoarseOptions options;
  options.expected_noise_tracker = 0.03;
  registration::IcpOptions final_icp;
  final_icp.estimate_scale = false;
  registration::IcpResult r;
  registration::CoarseResult coarse;
  double coarse_ms = 0, icp_ms = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    coarse = registration::coarse_align(*s.registrar, c.samples_tracker, 0.0254, options);
    const auto t1 = std::chrono::steady_clock::now();
    r = s.registrar->icp(c.samples_tracker, coarse.mesh_from_tracker, final_icp);
    coarse_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    icp_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  }
  report_error(state, c, r.mesh_from_tracker);
  state.counters["confidence"] = coarse.confidence;
  // Wall time of each part per iteration (the main thread's CPU time is what the benchmark's CPU column is).
  state.counters["coarse_ms"] = coarse_ms / static_cast<double>(state.iterations());
  state.counters["final_icp_ms"] = icp_ms / static_cast<double>(state.iterations());
  state.counters["final_icp_iterations"] = r.iterations;
  state.counters["triangles"] = static_cast<double>(s.mesh.face_count());
  state.counters["registrar_build_ms"] = s.build_ms;
}
BENCHMARK(BM_AutoAlignMeshSize)->DenseRange(0, 4)->ArgName("levels")->Unit(benchmark::kMillisecond)->Iterations(3);

// Wild samples (1% at 1e30 in, a tracker glitch) cost nothing: the same alignment as the clean run.
void BM_RegisterAutoWildSamples(benchmark::State& state) {
  const test::SyntheticCase& c = the_case();
  std::vector<Vec3d> samples = c.samples_tracker;
  const double distance = state.range(0) == 0 ? 0.0 : std::pow(10.0, static_cast<double>(state.range(0)));
  if (distance > 0) test::add_wild_samples(samples, samples.size() / 100, distance, 5);
  registration::RegisterOptions options;
  options.mesh_units = LengthUnit::m;
  registration::RegistrationRecord r;
  for (auto _ : state) r = registration::register_samples(registrar(), samples, {}, options);
  report_error(state, c, r.mesh_from_tracker);
  state.counters["rejected"] = static_cast<double>(r.rejected_samples);
  state.SetLabel(distance > 0 ? "1% of the samples wild" : "clean");
}
BENCHMARK(BM_RegisterAutoWildSamples)->Arg(0)->Arg(1)->Arg(6)->Arg(30)->ArgName("log10_in")->Unit(benchmark::kMillisecond);

// The object was nudged (slid 1.5 in and turned 10 degrees about its middle): re-registration from the
// previous transform.
void BM_Reregister(benchmark::State& state) {
  const test::SyntheticCase& c = the_case();
  Vec3d middle = Vec3d::Zero();
  for (const Vec3d& p : c.samples_tracker) middle += p / static_cast<double>(c.samples_tracker.size());
  Similarity nudge;
  nudge.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(10.0 * 3.14159265358979 / 180.0, Vec3d(0.2, 0.1, 1).normalized()));
  nudge.translation = middle - nudge.rotation * middle + Vec3d(1.5, -0.5, 0.2);
  test::SyntheticCase moved = c;
  for (Vec3d& p : moved.samples_tracker) p = nudge.apply(p);
  for (Vec3d& p : moved.surface_points_tracker) p = nudge.apply(p);
  moved.mesh_from_tracker = c.mesh_from_tracker * nudge.inverse();
  const Similarity before = c.mesh_from_tracker;
  registration::IcpResult r;
  for (auto _ : state) r = registrar().icp(moved.samples_tracker, before);
  report_error(state, moved, r.mesh_from_tracker);
  state.counters["iterations"] = r.iterations;
}
BENCHMARK(BM_Reregister)->Unit(benchmark::kMillisecond);

std::vector<Vec3f> near_surface_points(std::size_t count, float noise) {
  const std::vector<SurfacePoint> points = sample_surface(bunny().mesh, count, 11);
  std::mt19937 rng(12);
  std::normal_distribution<float> jitter(0.0f, noise);
  std::vector<Vec3f> out;
  for (const SurfacePoint& p : points)
    out.push_back(p.position.cast<float>() + Vec3f(jitter(rng), jitter(rng), jitter(rng)));
  return out;
}

void BM_SurfaceQueryClosestPoint(benchmark::State& state) {
  const spatial::SurfaceQuery& surface = registrar().surface();
  const std::vector<Vec3f> points = near_surface_points(4096, 0.001f);
  const float radius = state.range(0) == 0 ? std::numeric_limits<float>::infinity() : 0.002f;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(surface.closest_point(points[i++ & 4095], radius));
  }
  state.SetLabel(state.range(0) == 0 ? "unbounded" : "within 2 mm");
}
BENCHMARK(BM_SurfaceQueryClosestPoint)->Arg(0)->Arg(1);

void BM_SurfaceQueryIntersect(benchmark::State& state) {
  const spatial::SurfaceQuery& surface = registrar().surface();
  const std::vector<Vec3f> targets = near_surface_points(4096, 0.0f);
  const Vec3f eye = registrar().surface_centroid().cast<float>() + Vec3f(0, 0, 0.5f);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(surface.intersect(eye, targets[i++ & 4095] - eye));
  }
}
BENCHMARK(BM_SurfaceQueryIntersect);

// Visibility of every vertex from one brush position (the paint engine's `visible` occlusion).
void BM_SurfaceQueryOccludedMany(benchmark::State& state) {
  const spatial::SurfaceQuery& surface = registrar().surface();
  const std::vector<Vec3f>& targets = bunny().mesh.positions;
  const Vec3f eye = registrar().surface_centroid().cast<float>() + Vec3f(0, 0, 0.5f);
  std::vector<std::uint8_t> blocked(targets.size());
  for (auto _ : state) {
    surface.occluded_many(eye, targets, 1e-5f, blocked);
    benchmark::DoNotOptimize(blocked.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * targets.size()));
}
BENCHMARK(BM_SurfaceQueryOccludedMany)->Unit(benchmark::kMillisecond);

void BM_SurfaceQueryOccludedOneByOne(benchmark::State& state) {
  const spatial::SurfaceQuery& surface = registrar().surface();
  const std::vector<Vec3f>& targets = bunny().mesh.positions;
  const Vec3f eye = registrar().surface_centroid().cast<float>() + Vec3f(0, 0, 0.5f);
  std::size_t hidden = 0;
  for (auto _ : state) {
    for (const Vec3f& t : targets) hidden += surface.occluded(eye, t, 1e-5f);
  }
  benchmark::DoNotOptimize(hidden);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * targets.size()));
}
BENCHMARK(BM_SurfaceQueryOccludedOneByOne)->Unit(benchmark::kMillisecond);

void BM_SurfaceQueryRefit(benchmark::State& state) {
  Mesh mesh = bunny().mesh;
  spatial::SurfaceQuery surface(mesh);
  float offset = 0;
  for (auto _ : state) {
    offset += 1e-6f;
    for (Vec3f& p : mesh.positions) p.z() += offset;
    surface.refit();
  }
}
BENCHMARK(BM_SurfaceQueryRefit)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace scanpaint

BENCHMARK_MAIN();
