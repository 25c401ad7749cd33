#include "support/test_meshes.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numbers>
#include <stdexcept>

namespace scanpaint::test {

Mesh tetrahedron() {
  Mesh m;
  m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return m;
}

Mesh open_cone(int n, float radius, float height) {
  Mesh m;
  m.positions.push_back({0, 0, height});
  for (int i = 0; i < n; ++i) {
    const float a = 2.0f * std::numbers::pi_v<float> * static_cast<float>(i) / static_cast<float>(n);
    m.positions.push_back({radius * std::cos(a), radius * std::sin(a), 0});
  }
  for (int i = 0; i < n; ++i) {
    const auto a = static_cast<std::uint32_t>(1 + i);
    const auto b = static_cast<std::uint32_t>(1 + (i + 1) % n);
    m.triangles.push_back({0, a, b});
  }
  return m;
}

Mesh two_components() {
  Mesh a = tetrahedron();
  Mesh b = tetrahedron();
  for (auto& p : b.positions) p.x() += 3.0f;
  const auto offset = static_cast<std::uint32_t>(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return a;
}

Mesh bowtie_and_fan() {
  Mesh m;
  // Bowtie around vertex 0: triangles (0,1,2) and (0,3,4) share only vertex 0.
  m.positions = {{0, 0, 0}, {1, 1, 0}, {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0},
                 // Fan: edge (5,6) shared by three triangles with apexes 7, 8, 9.
                 {5, 0, 0}, {6, 0, 0}, {5.5f, 1, 0}, {5.5f, -1, 0}, {5.5f, 0, 1}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}, {5, 6, 7}, {6, 5, 8}, {5, 6, 9}};
  return m;
}

Mesh grid_plane(int nx, int ny, float h, Vec3f origin) {
  Mesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      m.positions.push_back(origin + Vec3f(static_cast<float>(i) * h, static_cast<float>(j) * h, 0));
  auto id = [nx](int i, int j) { return static_cast<std::uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

Mesh closed_cylinder() {
  Mesh m;
  const int segments = 64, rings = 16;
  for (int ring = 0; ring <= rings; ++ring)
    for (int k = 0; k < segments; ++k) {
      const double a = 2.0 * std::numbers::pi * k / segments;
      m.positions.emplace_back(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)),
                               -1.5f + 3.0f * static_cast<float>(ring) / rings);
    }
  const auto v = [&](int ring, int k) { return static_cast<std::uint32_t>(ring * segments + k % segments); };
  for (int ring = 0; ring < rings; ++ring)
    for (int k = 0; k < segments; ++k) {
      m.triangles.push_back({v(ring, k), v(ring, k + 1), v(ring + 1, k + 1)});
      m.triangles.push_back({v(ring, k), v(ring + 1, k + 1), v(ring + 1, k)});
    }
  const auto bottom = static_cast<std::uint32_t>(m.positions.size());
  m.positions.emplace_back(0.0f, 0.0f, -1.5f);
  m.positions.emplace_back(0.0f, 0.0f, 1.5f);
  for (int k = 0; k < segments; ++k) {
    m.triangles.push_back({bottom, v(0, k + 1), v(0, k)});
    m.triangles.push_back({bottom + 1, v(rings, k), v(rings, k + 1)});
  }
  compute_vertex_normals(m);
  return m;
}

Mesh icosphere(int levels) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  Mesh m;
  m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : m.positions) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto key = std::minmax(a, b);
      auto [it, inserted] = mid.try_emplace({key.first, key.second}, 0u);
      if (inserted) {
        it->second = static_cast<std::uint32_t>(m.positions.size());
        m.positions.push_back((m.positions[a] + m.positions[b]).normalized());
      }
      return it->second;
    };
    std::vector<Triangle> next;
    for (auto tri : m.triangles) {
      const auto ab = midpoint(tri[0], tri[1]), bc = midpoint(tri[1], tri[2]), ca = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], ab, ca});
      next.push_back({tri[1], bc, ab});
      next.push_back({tri[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.triangles = std::move(next);
  }
  return m;
}

void randomize_colors(Mesh& mesh, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  mesh.colors.resize(mesh.positions.size());
  for (auto& c : mesh.colors)
    c = {static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
         static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng))};
}

std::filesystem::path glmark2_bunny_path() {
  const std::filesystem::path path = "/usr/share/glmark2/models/bunny.obj";
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error(path.string() +
                             " is missing: this test needs the Debian package glmark2-data "
                             "(scripts/install-deps.sh installs it: sudo apt-get install glmark2-data)");
  }
  return path;
}

std::optional<std::filesystem::path> stanford_bunny_path() {
  // SCANPAINT_STANFORD_BUNNY overrides; otherwise the shared data folder beside the checkout.
  if (const char* env = std::getenv("SCANPAINT_STANFORD_BUNNY"); env && std::filesystem::exists(env))
    return std::filesystem::path(env);
  const std::filesystem::path beside = SCANPAINT_SOURCE_DIR "/../shared/data/stanford-bunny.obj";
  if (std::filesystem::exists(beside)) return beside;
  return std::nullopt;
}

}  // namespace scanpaint::test
