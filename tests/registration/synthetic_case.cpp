#include "synthetic_case.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include "core/sampling.h"
#include "io/mesh_io.h"

namespace scanpaint::test {

Mesh glmark2_bunny_in_metres(const std::filesystem::path& path) {
  Mesh mesh = io::read_mesh(path);
  const Vec3f extent = bounds(mesh).extent();
  // glmark2-data's bunny.obj spans x in [-1, 1]; anything else is not the file this test was written for.
  if (!(std::abs(extent.x() - 2.0f) < 0.02f && extent.y() > 1.9f && extent.z() > 1.5f)) {
    throw std::runtime_error(path.string() + ": unexpected extent for glmark2's bunny");
  }
  const float metres_per_unit = 0.155699f / extent.x();
  for (Vec3f& p : mesh.positions) p *= metres_per_unit;
  mesh.units = LengthUnit::m;
  return mesh;
}

Eigen::Quaterniond random_rotation(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Quaterniond(Eigen::Vector4d(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
}

SyntheticCase make_synthetic_case(const Mesh& mesh, const Eigen::Quaterniond& rotation, std::uint64_t seed,
                                  const SyntheticOptions& options) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> offset(20.0, 40.0);
  std::bernoulli_distribution sign(0.5);
  std::normal_distribution<double> noise(0.0, options.noise_in / std::sqrt(3.0));
  std::normal_distribution<double> normal(0.0, 1.0);

  SyntheticCase c;
  c.mesh_diagonal = bounds(mesh).diagonal();
  Similarity tracker_from_mesh;
  tracker_from_mesh.scale = 1.0 / 0.0254;  // metres to inches
  tracker_from_mesh.rotation = rotation.conjugate().normalized();
  for (int k = 0; k < 3; ++k) tracker_from_mesh.translation[k] = (sign(rng) ? 1.0 : -1.0) * offset(rng);
  c.mesh_from_tracker = tracker_from_mesh.inverse();

  const std::vector<SurfacePoint> points = sample_surface(mesh, options.sample_count, seed + 1);
  const auto lifted_count = static_cast<std::size_t>(options.lifted_fraction * static_cast<double>(points.size()));
  std::uniform_real_distribution<double> lift(options.lift_min_in, options.lift_max_in);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3d on_surface = tracker_from_mesh.apply(points[i].position);
    Vec3d sample = on_surface + Vec3d(noise(rng), noise(rng), noise(rng));
    // Spread the lifted ones through the list (every k-th), so no subset sees none of them.
    const bool lifted = lifted_count > 0 && i % (points.size() / lifted_count) == 0;
    if (lifted) sample += lift(rng) * tracker_from_mesh.apply_direction(points[i].normal);
    c.surface_points_tracker.push_back(on_surface);
    c.surface_normals_mesh.push_back(points[i].normal);
    c.lifted.push_back(lifted);
    c.samples_tracker.push_back(sample);
  }

  // Four well-spread vertices: the farthest from the centroid, the farthest from it, the farthest from
  // their line, and the farthest from their plane.
  // Only vertices of the surface: bun_zipper keeps over a thousand unreferenced ones.
  const auto& v = mesh.positions;
  std::vector<bool> referenced(v.size(), false);
  for (const Triangle& t : mesh.triangles) {
    for (const std::uint32_t i : t) referenced[i] = true;
  }
  Vec3d centroid = Vec3d::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (referenced[i]) {
      centroid += v[i].cast<double>();
      ++used;
    }
  }
  centroid /= static_cast<double>(used);
  const auto argmax = [&](auto score) {
    std::size_t best = 0;
    double best_score = -1;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!referenced[i]) continue;
      const double s = score(v[i].cast<double>());
      if (s > best_score) {
        best_score = s;
        best = i;
      }
    }
    return best;
  };
  const std::size_t a = argmax([&](const Vec3d& p) { return (p - centroid).norm(); });
  const Vec3d pa = v[a].cast<double>();
  const std::size_t b = argmax([&](const Vec3d& p) { return (p - pa).norm(); });
  const Vec3d pb = v[b].cast<double>();
  const Vec3d ab = (pb - pa).normalized();
  const std::size_t cc = argmax([&](const Vec3d& p) { return ((p - pa) - (p - pa).dot(ab) * ab).norm(); });
  const Vec3d pc = v[cc].cast<double>();
  const Vec3d plane_normal = (pb - pa).cross(pc - pa).normalized();
  const std::size_t d = argmax([&](const Vec3d& p) { return std::abs((p - pa).dot(plane_normal)); });
  for (const std::size_t index : {a, b, cc, d}) {
    registration::CorrespondencePair pair;
    pair.mesh = v[index].cast<double>();
    const Vec3d error = Vec3d(normal(rng), normal(rng), normal(rng)).normalized() * options.pair_error_in;
    pair.tracker = tracker_from_mesh.apply(pair.mesh) + error;
    c.pairs.push_back(pair);
    c.pair_vertices.push_back(static_cast<std::uint32_t>(index));
  }
  return c;
}

RegistrationError registration_error(const SyntheticCase& c, const Similarity& estimate) {
  RegistrationError e;
  e.rotation_deg = estimate.rotation.angularDistance(c.mesh_from_tracker.rotation) * 180.0 / 3.14159265358979323846;
  e.scale_relative = std::abs(estimate.scale / c.mesh_from_tracker.scale - 1.0);
  double sum = 0;
  for (const Vec3d& p : c.surface_points_tracker) sum += (estimate.apply(p) - c.mesh_from_tracker.apply(p)).norm();
  e.mean_displacement_relative = sum / static_cast<double>(c.surface_points_tracker.size()) / c.mesh_diagonal;
  return e;
}

bool within_tolerance(const RegistrationError& e) {
  return e.rotation_deg <= 0.1 && e.scale_relative <= 0.002 && e.mean_displacement_relative <= 0.0007;
}

Mesh closed_cylinder(int segments, int rings, float radius, float height) {
  Mesh mesh;
  const auto ring_vertex = [&](int ring, int k) { return static_cast<std::uint32_t>(ring * segments + (k % segments)); };
  for (int ring = 0; ring <= rings; ++ring) {
    const float z = -0.5f * height + height * static_cast<float>(ring) / static_cast<float>(rings);
    for (int k = 0; k < segments; ++k) {
      const double a = 2.0 * 3.14159265358979323846 * k / segments;
      mesh.positions.emplace_back(radius * static_cast<float>(std::cos(a)), radius * static_cast<float>(std::sin(a)), z);
    }
  }
  for (int ring = 0; ring < rings; ++ring) {
    for (int k = 0; k < segments; ++k) {
      const std::uint32_t a = ring_vertex(ring, k), b = ring_vertex(ring, k + 1);
      const std::uint32_t c = ring_vertex(ring + 1, k + 1), d = ring_vertex(ring + 1, k);
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    }
  }
  const auto bottom = static_cast<std::uint32_t>(mesh.positions.size());
  mesh.positions.emplace_back(0.0f, 0.0f, -0.5f * height);
  const auto top = static_cast<std::uint32_t>(mesh.positions.size());
  mesh.positions.emplace_back(0.0f, 0.0f, 0.5f * height);
  for (int k = 0; k < segments; ++k) {
    mesh.triangles.push_back({bottom, ring_vertex(0, k + 1), ring_vertex(0, k)});
    mesh.triangles.push_back({top, ring_vertex(rings, k), ring_vertex(rings, k + 1)});
  }
  mesh.units = LengthUnit::m;
  return mesh;
}

std::vector<std::size_t> add_wild_samples(std::vector<Vec3d>& samples, std::size_t count, double distance,
                                          std::uint64_t seed) {
  Vec3d centroid = Vec3d::Zero();
  for (const Vec3d& s : samples) centroid += s;
  centroid /= static_cast<double>(samples.size());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::size_t> where;
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3d direction = Vec3d(normal(rng), normal(rng), normal(rng)).normalized();
    std::uniform_int_distribution<std::size_t> at(0, samples.size());
    const std::size_t k = at(rng);
    samples.insert(samples.begin() + static_cast<std::ptrdiff_t>(k), centroid + distance * direction);
    for (std::size_t& w : where) w += w >= k ? 1 : 0;
    where.push_back(k);
  }
  return where;
}

}  // namespace scanpaint::test
