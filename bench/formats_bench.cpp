// OBJ, OFF, STL, GLB, 3MF and VRML throughput on the glmark2 bunny and its 1→4 subdivisions, parsing from and encoding
// to memory (no disk), so the figures are the formats' own cost. MB/s is bytes of file per second.

#include <benchmark/benchmark.h>

#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core/subdivide.h"
#include "io/formats.h"
#include "io/mesh_io.h"

namespace scanpaint {
namespace {

// Counts bytes and discards them, to time encoding alone.
class CountingSink final : public io::ByteSink {
 public:
  void write(const void* /*data*/, std::size_t size) override { bytes_ += size; }
  using io::ByteSink::write;
  std::size_t bytes() const { return bytes_; }

 private:
  std::size_t bytes_ = 0;
};

// The bunny at a subdivision level with normals and random opaque colours (what a painted scan saves).
const Mesh& painted_bunny(int levels) {
  static std::map<int, Mesh> cache;
  auto it = cache.find(levels);
  if (it == cache.end()) {
    Mesh mesh = subdivide_midpoint(io::read_mesh("/usr/share/glmark2/models/bunny.obj"), levels);
    if (!mesh.has_normals()) compute_vertex_normals(mesh);
    std::mt19937 rng(7);
    mesh.colors.resize(mesh.vertex_count());
    for (Rgba8& c : mesh.colors) {
      const std::uint32_t bits = rng();
      c = {static_cast<std::uint8_t>(bits), static_cast<std::uint8_t>(bits >> 8),
           static_cast<std::uint8_t>(bits >> 16), 255};
    }
    mesh.materials.assign(mesh.vertex_count(), kDefaultMaterial);
    it = cache.emplace(levels, std::move(mesh)).first;
  }
  return it->second;
}

using Writer = void (*)(const Mesh&, io::ByteSink&, const io::WriteOptions&);
using Reader = Mesh (*)(std::span<const char>, const std::filesystem::path&, const io::ReadOptions&);

const std::vector<char>& encoded(const char* format, Writer writer, int levels) {
  static std::map<std::pair<std::string, int>, std::vector<char>> cache;
  auto& bytes = cache[{format, levels}];
  if (bytes.empty()) {
    io::MemorySink sink;
    writer(painted_bunny(levels), sink, io::WriteOptions{});
    bytes = std::move(sink.bytes());
  }
  return bytes;
}

void set_counters(benchmark::State& state, const Mesh& mesh, std::size_t file_bytes) {
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(file_bytes));
  state.counters["faces"] = static_cast<double>(mesh.face_count());
  state.counters["file_MB"] = static_cast<double>(file_bytes) / 1e6;
}

void run_read(benchmark::State& state, const char* format, Reader read, Writer write) {
  const std::vector<char>& bytes = encoded(format, write, static_cast<int>(state.range(0)));
  Mesh mesh;
  for (auto _ : state) {
    mesh = read(bytes, format, io::ReadOptions{});
    benchmark::DoNotOptimize(mesh.triangles.data());
  }
  set_counters(state, mesh, bytes.size());
}

void run_write(benchmark::State& state, Writer write) {
  const Mesh& mesh = painted_bunny(static_cast<int>(state.range(0)));
  std::size_t size = 0;
  for (auto _ : state) {
    CountingSink sink;
    write(mesh, sink, io::WriteOptions{});
    size = sink.bytes();
  }
  set_counters(state, mesh, size);
}

// write_obj also takes the OBJ's file name (for its MTL); the benchmarks write untextured meshes.
void write_plain_obj(const Mesh& mesh, io::ByteSink& sink, const io::WriteOptions& options) { io::write_obj(mesh, sink, options); }
void BM_ObjRead(benchmark::State& state) { run_read(state, "bunny.obj", read_obj, write_plain_obj); }
void BM_ObjWrite(benchmark::State& state) { run_write(state, write_plain_obj); }
void BM_OffRead(benchmark::State& state) { run_read(state, "bunny.off", read_off, write_off); }
void BM_OffWrite(benchmark::State& state) { run_write(state, write_off); }
void BM_StlBinaryRead(benchmark::State& state) { run_read(state, "bunny.stl", read_stl, write_stl); }
void BM_StlBinaryWrite(benchmark::State& state) { run_write(state, write_stl); }
// The print formats, written only: 3MF (XML deflated into a ZIP: the compression is most of the cost) and VRML.
void BM_ThreeMfWrite(benchmark::State& state) {
  run_write(state, [](const Mesh& mesh, io::ByteSink& sink, const io::WriteOptions& options) { io::write_3mf(mesh, sink, options); });
}
void BM_VrmlWrite(benchmark::State& state) { run_write(state, write_vrml); }
void BM_GlbRead(benchmark::State& state) { run_read(state, "bunny.glb", read_glb, write_glb); }
void BM_GlbWrite(benchmark::State& state) { run_write(state, write_glb); }

// Arg: subdivision level of the bunny (0: 69,666 faces, 2: 1.1M, 4: 17.8M).
BENCHMARK(BM_ObjRead)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ObjWrite)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OffRead)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OffWrite)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StlBinaryRead)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StlBinaryWrite)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ThreeMfWrite)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VrmlWrite)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GlbRead)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GlbWrite)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

// The original glmark2 file (no colours), parsed from memory.
const std::vector<char>& glmark2_bunny_bytes() {
  static const std::vector<char> bytes = [] {
    std::ifstream file("/usr/share/glmark2/models/bunny.obj", std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
  }();
  return bytes;
}

void BM_ReadGlmark2BunnyObj(benchmark::State& state) {
  const std::vector<char>& bytes = glmark2_bunny_bytes();
  Mesh mesh;
  for (auto _ : state) {
    mesh = io::read_obj(bytes, "bunny.obj");
    benchmark::DoNotOptimize(mesh.triangles.data());
  }
  set_counters(state, mesh, bytes.size());
}
BENCHMARK(BM_ReadGlmark2BunnyObj)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace scanpaint

BENCHMARK_MAIN();
