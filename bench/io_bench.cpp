// Mesh I/O throughput: loading the glmark2 bunny OBJ, and writing and reading binary PLY of the bunny
// subdivided 4 times (17.8M triangles). The subdivided mesh and its PLY file are built once per process;
// the file is written to /tmp once and read back from the page cache (warm), as an editor re-opening a scan
// would. MB/s is bytes of file per second (state.SetBytesProcessed). The big cases run five repetitions: on
// this VM the first touch of fresh memory in a process is several times slower than later ones, so the
// first repetition shows a cold load and the median a warm one.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>
#include <vector>

#include "core/subdivide.h"
#include "io/formats.h"
#include "io/mapped_file.h"
#include "io/mesh_io.h"

namespace scanpaint {
namespace {

const std::filesystem::path kBunnyObj = "/usr/share/glmark2/models/bunny.obj";

// Counts bytes and discards them, to time encoding alone.
class CountingSink final : public io::ByteSink {
 public:
  void write(const void* /*data*/, std::size_t size) override { bytes_ += size; }
  using io::ByteSink::write;
  std::size_t bytes() const { return bytes_; }

 private:
  std::size_t bytes_ = 0;
};

// The bunny at a subdivision level, in two variants: as loaded (positions and faces only), and "full" with
// area-weighted normals and random RGBA, the layout a painted scan is saved in.
struct Fixture {
  Mesh mesh;
  std::filesystem::path ply_path;
  std::vector<char> ply_bytes;
};

// Removes the fixture files when the program ends.
struct TempFiles {
  std::vector<std::filesystem::path> paths;
  ~TempFiles() {
    std::error_code ignored;
    for (const auto& p : paths) std::filesystem::remove(p, ignored);
  }
};

const Fixture& bunny(int levels, bool full) {
  static TempFiles temp_files;
  static std::map<std::pair<int, bool>, Fixture> cache;
  const auto key = std::make_pair(levels, full);
  auto it = cache.find(key);
  if (it == cache.end()) {
    Fixture f;
    f.mesh = subdivide_midpoint(io::read_mesh(kBunnyObj), levels);
    if (full) {
      if (!f.mesh.has_normals()) compute_vertex_normals(f.mesh);
      std::mt19937 rng(7);
      f.mesh.colors.resize(f.mesh.vertex_count());
      for (Rgba8& c : f.mesh.colors) {
        const std::uint32_t bits = rng();
        c = {static_cast<std::uint8_t>(bits), static_cast<std::uint8_t>(bits >> 8),
             static_cast<std::uint8_t>(bits >> 16), 255};
      }
    } else {
      f.mesh.normals.clear();
    }
    f.ply_path = std::filesystem::temp_directory_path() /
                 ("scanpaint-bench-bunny" + std::to_string(levels) + (full ? "-full" : "") + ".ply");
    io::write_mesh(f.mesh, f.ply_path);
    temp_files.paths.push_back(f.ply_path);
    const io::MappedFile file(f.ply_path);
    f.ply_bytes.assign(file.bytes().begin(), file.bytes().end());
    it = cache.emplace(key, std::move(f)).first;
  }
  return it->second;
}

void set_counters(benchmark::State& state, const Mesh& mesh, std::size_t file_bytes) {
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(file_bytes));
  state.counters["faces"] = static_cast<double>(mesh.face_count());
  state.counters["vertices"] = static_cast<double>(mesh.vertex_count());
  state.counters["file_MB"] = static_cast<double>(file_bytes) / 1e6;
}

void BM_ReadBunnyObj(benchmark::State& state) {
  const auto file_bytes = std::filesystem::file_size(kBunnyObj);
  Mesh mesh;
  for (auto _ : state) {
    mesh = io::read_mesh(kBunnyObj);
    benchmark::DoNotOptimize(mesh.positions.data());
  }
  set_counters(state, mesh, file_bytes);
}
BENCHMARK(BM_ReadBunnyObj)->Unit(benchmark::kMillisecond)->UseRealTime();

// Args: subdivision level, full (normals + RGBA) or not.
void BM_PlyReadBinaryFile(benchmark::State& state) {
  const Fixture& f = bunny(static_cast<int>(state.range(0)), state.range(1) != 0);
  for (auto _ : state) {
    Mesh mesh = io::read_mesh(f.ply_path);
    benchmark::DoNotOptimize(mesh.triangles.data());
  }
  set_counters(state, f.mesh, f.ply_bytes.size());
}
BENCHMARK(BM_PlyReadBinaryFile)
    ->Args({4, 0})
    ->Args({4, 1})
    ->Repetitions(5)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_PlyReadBinaryMemory(benchmark::State& state) {
  const Fixture& f = bunny(static_cast<int>(state.range(0)), state.range(1) != 0);
  for (auto _ : state) {
    Mesh mesh = io::read_ply(f.ply_bytes, f.ply_path);
    benchmark::DoNotOptimize(mesh.triangles.data());
  }
  set_counters(state, f.mesh, f.ply_bytes.size());
}
BENCHMARK(BM_PlyReadBinaryMemory)
    ->Args({4, 0})
    ->Args({4, 1})
    ->Repetitions(5)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Encoding only: the bytes go to a sink that discards them.
void BM_PlyWriteBinaryEncode(benchmark::State& state) {
  const Fixture& f = bunny(static_cast<int>(state.range(0)), state.range(1) != 0);
  for (auto _ : state) {
    CountingSink sink;
    io::write_ply(f.mesh, sink);
    benchmark::DoNotOptimize(sink.bytes());
  }
  set_counters(state, f.mesh, f.ply_bytes.size());
}
BENCHMARK(BM_PlyWriteBinaryEncode)->Args({4, 0})->Args({4, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole save: write_mesh through AtomicFile (temporary file, fsync, rename).
void BM_PlyWriteBinaryFile(benchmark::State& state) {
  const Fixture& f = bunny(static_cast<int>(state.range(0)), state.range(1) != 0);
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "scanpaint-bench-write.ply";
  for (auto _ : state) io::write_mesh(f.mesh, out);
  std::filesystem::remove(out);
  set_counters(state, f.mesh, f.ply_bytes.size());
}
BENCHMARK(BM_PlyWriteBinaryFile)
    ->Args({4, 0})
    ->Args({4, 1})
    ->Repetitions(5)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Ascii is not the fast format, but should not be a bottleneck either: the bunny subdivided twice (1.1M
// triangles) with normals and colours.
void BM_PlyAscii(benchmark::State& state) {
  const Fixture& f = bunny(2, true);
  io::WriteOptions options;
  options.ascii = true;
  io::MemorySink text;
  io::write_ply(f.mesh, text, options);
  const bool read = state.range(0) != 0;
  for (auto _ : state) {
    if (read) {
      Mesh mesh = io::read_ply(text.bytes(), "bunny2.ply");
      benchmark::DoNotOptimize(mesh.triangles.data());
    } else {
      CountingSink sink;
      io::write_ply(f.mesh, sink, options);
      benchmark::DoNotOptimize(sink.bytes());
    }
  }
  set_counters(state, f.mesh, text.bytes().size());
}
BENCHMARK(BM_PlyAscii)->ArgName("read")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace scanpaint

BENCHMARK_MAIN();
