#include "session/hash.h"

#include <bit>
#include <cstring>

namespace scanpaint::session {
namespace {

constexpr std::uint64_t kPrime1 = 0x9E3779B185EBCA87ull;
constexpr std::uint64_t kPrime2 = 0xC2B2AE3D27D4EB4Full;

std::uint64_t mix(std::uint64_t x) noexcept {
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

template <class T>
std::uint64_t hash_array(const std::vector<T>& v, std::uint64_t h) noexcept {
  h = hash64(v.data(), v.size() * sizeof(T), h);
  return mix(h ^ v.size());
}

}  // namespace

std::uint64_t hash64(const void* data, std::size_t size, std::uint64_t seed) noexcept {
  const auto* p = static_cast<const unsigned char*>(data);
  // Four independent lanes keep the multiplies pipelined (several GB/s).
  std::uint64_t lane[4] = {seed + kPrime1 + kPrime2, seed + kPrime2, seed, seed - kPrime1};
  std::size_t left = size;
  while (left >= 32) {
    for (int i = 0; i < 4; ++i) {
      std::uint64_t w;
      std::memcpy(&w, p + 8 * i, 8);
      lane[i] = std::rotl(lane[i] + w * kPrime2, 31) * kPrime1;
    }
    p += 32;
    left -= 32;
  }
  std::uint64_t h = std::rotl(lane[0], 1) + std::rotl(lane[1], 7) + std::rotl(lane[2], 12) + std::rotl(lane[3], 18);
  while (left >= 8) {
    std::uint64_t w;
    std::memcpy(&w, p, 8);
    h = std::rotl(h ^ (w * kPrime2), 27) * kPrime1 + kPrime2;
    p += 8;
    left -= 8;
  }
  while (left > 0) {
    h = std::rotl(h ^ (*p++ * kPrime1), 11) * kPrime2;
    --left;
  }
  return mix(h ^ size);
}

std::uint64_t mesh_hash(const Mesh& mesh) noexcept {
  std::uint64_t h = hash_array(mesh.positions, 1);
  h = hash_array(mesh.triangles, h);
  h = hash_array(mesh.normals, h);
  h = hash_array(mesh.colors, h);
  h = hash_array(mesh.materials, h);
  // Only for textured meshes, so that the hashes of meshes without texture coordinates stay as they were
  // (journals written before texture coordinates existed still match their projects).
  if (mesh.has_uvs() || !mesh.face_textures.empty() || mesh.has_textures()) {
    h = hash_array(mesh.uvs, h);
    h = hash_array(mesh.uv_triangles, h);
    h = hash_array(mesh.face_textures, h);
    for (const Texture& t : mesh.textures) {
      h = hash_array(std::vector<char>(t.name.begin(), t.name.end()), h);
      h = hash_array(t.texels, h ^ (static_cast<std::uint64_t>(t.width) << 32 | static_cast<std::uint32_t>(t.height)));
    }
  }
  return mix(h ^ static_cast<std::uint64_t>(mesh.units));
}

}  // namespace scanpaint::session
