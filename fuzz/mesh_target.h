#pragma once
// The contract every mesh reader is fuzzed against (io/mesh_io.h): it returns a valid mesh or throws IoError
// (or ResourceLimit for a size the machine cannot hold). A mesh it returns must survive a round trip
// through binary PLY, the format that carries every attribute, bit for bit.

#include <cstring>

#include "core/errors.h"
#include "core/mesh.h"
#include "fuzz/fuzz_support.h"
#include "io/formats.h"

namespace scanpaint::fuzz {

inline bool same_bits(const void* a, const void* b, std::size_t bytes) { return bytes == 0 || std::memcmp(a, b, bytes) == 0; }

template <class T>
bool same_array(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && same_bits(a.data(), b.data(), a.size() * sizeof(T));
}

inline bool same_mesh(const Mesh& a, const Mesh& b) {
  return same_array(a.positions, b.positions) && same_array(a.triangles, b.triangles) &&
         same_array(a.normals, b.normals) && same_array(a.colors, b.colors) &&
         same_array(a.materials, b.materials) && a.units == b.units;
}

using MeshReader = Mesh (*)(std::span<const char>, const std::filesystem::path&, const io::ReadOptions&);

inline int fuzz_mesh_reader(MeshReader reader, const std::uint8_t* data, std::size_t size) {
  Mesh mesh;
  try {
    mesh = reader(as_chars(data, size), "fuzz-input", io::ReadOptions{});
  } catch (const IoError&) {
    return 0;
  } catch (const ResourceLimit&) {
    return 0;
  }
  try {
    mesh.validate();
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz_fail("a reader returned a mesh that does not validate");
  }
  io::MemorySink sink;
  io::write_ply(mesh, sink);
  Mesh again;
  try {
    again = io::read_ply(sink.bytes(), "round-trip.ply", io::ReadOptions{});
  } catch (const IoError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz_fail("binary PLY written from a read mesh does not read back");
  }
  FUZZ_EXPECT(same_mesh(mesh, again));
  return 0;
}

}  // namespace scanpaint::fuzz
