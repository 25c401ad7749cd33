// The cost of protecting a painting: journal appends per sample against the paint itself, replay
// (recovery) speed, project save and load, and the fdatasync window a power loss could cost. Strokes of
// 200 samples are painted across the glmark2 bunny (34,835 vertices) with sphere brushes of 1 %, 3 % and
// 10 % of its diagonal. Files go to $SCANPAINT_BENCH_DIR or the current directory (a real disk: /tmp may
// be a tmpfs, where fdatasync costs nothing).

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <vector>

#include "io/mapped_file.h"
#include "io/mesh_io.h"
#include "paint/canvas.h"
#include "session/journal.h"
#include "session/project.h"

namespace scanpaint {
namespace {

namespace fs = std::filesystem;

fs::path bench_dir() {
  const char* dir = std::getenv("SCANPAINT_BENCH_DIR");
  fs::path p = fs::path(dir ? dir : ".") / "session-bench";
  fs::create_directories(p);
  return p;
}

const Mesh& bunny() {
  static const Mesh mesh = [] {
    Mesh m = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
    m.ensure_colors();
    compute_vertex_normals(m);
    return m;
  }();
  return mesh;
}

// A sphere brush of `fraction` of the bunny's diagonal, blending red.
paint::Brush bunny_brush(double fraction) {
  paint::Brush b;
  b.shape.radius = static_cast<float>(fraction * bounds(bunny()).diagonal());
  b.filter.kind = paint::FilterKind::blend;
  b.filter.alpha = 0.5f;
  return b;
}

// A stroke across the bunny: from its leftmost to its rightmost vertex, each sample at the vertex nearest
// the straight line between them, the brush pointing into the surface there.
paint::BrushPose stroke_pose(int i, int n) {
  static const std::vector<paint::BrushPose> poses = [n] {
    const Mesh& m = bunny();
    std::size_t left = 0, right = 0;
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
      if (m.positions[v].x() < m.positions[left].x()) left = v;
      if (m.positions[v].x() > m.positions[right].x()) right = v;
    }
    std::vector<paint::BrushPose> out;
    for (int k = 0; k < n; ++k) {
      const float t = static_cast<float>(k) / static_cast<float>(n - 1);
      const Vec3f target = (1 - t) * m.positions[left] + t * m.positions[right];
      std::size_t best = 0;
      for (std::size_t v = 0; v < m.vertex_count(); ++v)
        if ((m.positions[v] - target).squaredNorm() < (m.positions[best] - target).squaredNorm()) best = v;
      out.push_back(paint::BrushPose::pointing(m.positions[best] + 0.01f * m.normals[best], -m.normals[best]));
    }
    return out;
  }();
  return poses[static_cast<std::size_t>(i) % poses.size()];
}

// The change sets of one stroke of n samples, painted once (the journal's input).
struct Stroke {
  Mesh mesh;
  std::vector<paint::ChangeSet> changes;
  double changed_vertices_per_sample = 0;
};

Stroke paint_stroke(double fraction, int n) {
  Stroke s;
  s.mesh = bunny();
  paint::Canvas canvas(s.mesh, bunny_brush(fraction));
  std::size_t total = 0;
  for (int i = 0; i < n; ++i) {
    s.changes.push_back(canvas.paint(stroke_pose(i, n)));
    total += s.changes.back().vertices.size();
  }
  s.changed_vertices_per_sample = static_cast<double>(total) / n;
  return s;
}

// The paint engine's own cost per sample, for comparison.
void BM_PaintSample(benchmark::State& state) {
  const double fraction = static_cast<double>(state.range(0)) / 1000.0;
  Mesh mesh = bunny();
  paint::Canvas canvas(mesh, bunny_brush(fraction));
  constexpr int n = 200;
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(canvas.paint(stroke_pose(i % n, n)).vertices.size());
    if (++i % n == 0) canvas.end_stroke();
  }
}
BENCHMARK(BM_PaintSample)->Arg(10)->Arg(30)->Arg(100)->Unit(benchmark::kMicrosecond);

// One journal append per sample: encode the changed vertices' values, CRC, one write(). Arg 1: brush size in
// thousandths of the diagonal; arg 2: 1 with the fdatasync flusher running beside it.
void BM_JournalAppend(benchmark::State& state) {
  const Stroke stroke = paint_stroke(static_cast<double>(state.range(0)) / 1000.0, 200);
  session::JournalOptions options;
  options.sync = state.range(1) != 0;
  const fs::path path = bench_dir() / "append.journal";
  auto journal = std::make_unique<session::JournalWriter>(path, session::JournalBase::of(1, stroke.mesh), options);
  std::size_t i = 0;
  const auto start_bytes = journal->stats().bytes;
  for (auto _ : state) {
    journal->append(stroke.mesh, stroke.changes[i++ % stroke.changes.size()]);
  }
  const auto stats = journal->stats();
  state.counters["bytes/sample"] =
      static_cast<double>(stats.bytes - start_bytes) / static_cast<double>(state.iterations());
  state.counters["vertices/sample"] = stroke.changed_vertices_per_sample;
  state.counters["syncs"] = static_cast<double>(stats.syncs);
  journal.reset();
  fs::remove(path);
}
BENCHMARK(BM_JournalAppend)
    ->Args({10, 0})
    ->Args({30, 0})
    ->Args({100, 0})
    ->Args({30, 1})
    ->Args({100, 1})
    ->Unit(benchmark::kMicrosecond);

// Recovery: replaying a journal of 2,000 samples (ten strokes of 200) onto the saved mesh; with the second
// argument 1, rebuilding the undo history on the way (ReplayOptions::history) as Session does.
void BM_Replay(benchmark::State& state) {
  const Stroke stroke = paint_stroke(static_cast<double>(state.range(0)) / 1000.0, 200);
  const bool with_history = state.range(1) != 0;
  const fs::path path = bench_dir() / "replay.journal";
  {
    session::JournalOptions options;
    options.sync = false;
    session::JournalWriter journal(path, session::JournalBase::of(1, bunny()), options);
    for (int k = 0; k < 10; ++k) {
      for (const auto& c : stroke.changes) journal.append(stroke.mesh, c);
      journal.end_group(session::GroupKind::stroke);
    }
  }
  const io::MappedFile file(path);
  Mesh mesh;
  std::size_t steps = 0;
  for (auto _ : state) {
    state.PauseTiming();
    mesh = bunny();
    paint::UndoHistory history(paint::CanvasOptions{}.undo_budget_bytes);
    session::ReplayOptions options{false};
    if (with_history) options.history = &history;
    state.ResumeTiming();
    const auto r = session::replay_journal(file.bytes(), path, mesh, options);
    benchmark::DoNotOptimize(r.records);
    steps = history.undo_depth();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * file.bytes().size()));
  state.counters["samples"] = 2000;
  state.counters["undo_steps"] = static_cast<double>(steps);
  fs::remove(path);
}
BENCHMARK(BM_Replay)->Args({30, 0})->Args({100, 0})->Args({30, 1})->Args({100, 1})->Unit(benchmark::kMillisecond);

void BM_ProjectSave(benchmark::State& state) {
  session::Project project;
  project.mesh = bunny();
  project.mesh.ensure_materials();
  const fs::path path = bench_dir() / "bunny.scanpaint";
  for (auto _ : state) session::save_project(project, path);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(path)));
}
BENCHMARK(BM_ProjectSave)->Unit(benchmark::kMillisecond);

void BM_ProjectLoad(benchmark::State& state) {
  session::Project project;
  project.mesh = bunny();
  project.mesh.ensure_materials();
  const fs::path path = bench_dir() / "bunny.scanpaint";
  session::save_project(project, path);
  for (auto _ : state) benchmark::DoNotOptimize(session::load_project(path).mesh.vertex_count());
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * fs::file_size(path)));
}
BENCHMARK(BM_ProjectLoad)->Unit(benchmark::kMillisecond);

// The power-loss window: painting at 125 Hz for 3 s with the flusher on (50 ms interval), the longest
// time any record waited for its fdatasync to finish, and the longest fdatasync.
void BM_SyncWindow(benchmark::State& state) {
  const Stroke stroke = paint_stroke(0.03, 200);
  const fs::path path = bench_dir() / "window.journal";
  for (auto _ : state) {
    session::JournalWriter journal(path, session::JournalBase::of(1, stroke.mesh));
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < 375; ++i) {
      journal.append(stroke.mesh, stroke.changes[static_cast<std::size_t>(i) % stroke.changes.size()]);
      next += std::chrono::milliseconds(8);
      std::this_thread::sleep_until(next);
    }
    const auto stats = journal.stats();
    state.counters["max_unsynced_ms"] = stats.max_unsynced_ms;
    state.counters["max_fdatasync_ms"] = stats.max_sync_ms;
    state.counters["syncs"] = static_cast<double>(stats.syncs);
  }
  fs::remove(path);
}
BENCHMARK(BM_SyncWindow)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace scanpaint
BENCHMARK_MAIN();
