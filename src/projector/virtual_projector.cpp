#include "projector/virtual_projector.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "core/errors.h"
#include "spatial/surface_query.h"

namespace scanpaint::projector {
namespace {

struct BoundingSphere {
  Eigen::Vector3d centre;
  double radius = 0;
};

BoundingSphere bounding_sphere_of(const Mesh& scene) {
  const Aabb box = bounds(scene);
  if (box.empty()) throw InvalidInput("the virtual projector's scene has no vertices");
  BoundingSphere s;
  s.centre = (0.5f * (box.min + box.max)).cast<double>();
  for (const Vec3f& p : scene.positions) s.radius = std::max(s.radius, (p.cast<double>() - s.centre).norm());
  if (!(s.radius > 0)) throw InvalidInput("the virtual projector's scene is a single point");
  return s;
}

}  // namespace

ProjectorModel random_projector(const Mesh& scene, const VirtualProjectorOptions& options) {
  if (options.width <= 0 || options.height <= 0) throw InvalidInput("the virtual projector's size must be positive");
  if (!(options.fill > 0)) throw InvalidInput("the virtual projector's fill must be positive");
  const BoundingSphere sphere = bounding_sphere_of(scene);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto between = [&](double a, double b) { return a + (b - a) * uniform(rng); };

  ProjectorModel m;
  m.width = options.width;
  m.height = options.height;
  m.fx = options.width * between(1.0, 1.4);
  m.fy = m.fx * between(0.995, 1.005);
  m.cx = 0.5 * (options.width - 1) + options.width * between(-0.02, 0.02);
  m.cy = 0.5 * (options.height - 1) + options.height * between(-0.1, 0.1);
  m.distortion = {between(-0.08, 0.04), between(-0.02, 0.04), between(-1e-3, 1e-3), between(-1e-3, 1e-3), 0.0};

  // From a random direction, at the distance where the sphere fills `fill` of the image height.
  std::normal_distribution<double> normal(0.0, 1.0);
  // One draw per statement: the order of a constructor's arguments is unspecified.
  const auto gaussian3 = [&] {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = normal(rng);
    return v;
  };
  Eigen::Vector3d towards_eye = gaussian3();
  towards_eye.normalize();
  if (options.above) {
    const Eigen::Vector3d up = options.above->normalized();
    Eigen::Vector3d across = towards_eye - towards_eye.dot(up) * up;
    if (across.norm() < 1e-9) across = up.unitOrthogonal();
    const double elevation = between(20.0, 70.0) * 3.141592653589793 / 180;
    towards_eye = std::cos(elevation) * across.normalized() + std::sin(elevation) * up;
  }
  const double distance = 2 * sphere.radius * m.fy / (options.fill * options.height);
  const Eigen::Vector3d eye = sphere.centre + distance * towards_eye;
  const Eigen::Vector3d z = -towards_eye;
  Eigen::Vector3d x = gaussian3().cross(z);
  if (x.norm() < 1e-6) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d look;
  look.row(0) = x;
  look.row(1) = y;
  look.row(2) = z;
  // Turn so that the image's centre pixel, not the principal point, lands on the sphere's centre.
  const Eigen::Vector2d centre_pixel(0.5 * (m.width - 1), 0.5 * (m.height - 1));
  const std::optional<Eigen::Vector2d> n = m.undistort(
      Eigen::Vector2d((centre_pixel.x() - m.cx) / m.fx, (centre_pixel.y() - m.cy) / m.fy));
  const Eigen::Vector3d centre_direction = n ? Eigen::Vector3d(n->x(), n->y(), 1.0).normalized() : Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d R = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), centre_direction).toRotationMatrix() * look;
  m.projector_from_tracker = Eigen::Isometry3d::Identity();
  m.projector_from_tracker.linear() = R;
  m.projector_from_tracker.translation() = -(R * eye);
  return m;
}

void add_backdrop(Mesh& scene, const ProjectorModel& projector) {
  const BoundingSphere sphere = bounding_sphere_of(scene);
  const Eigen::Isometry3d tracker_from_projector = projector.projector_from_tracker.inverse();
  const double depth = (projector.projector_from_tracker * sphere.centre).z() + sphere.radius;
  // Half the image's extent at that depth, with room for the distortion and the principal point's shift.
  const double half = 1.5 * depth * std::max(projector.width / projector.fx, projector.height / projector.fy);
  const std::uint32_t first = static_cast<std::uint32_t>(scene.positions.size());
  for (const auto& [a, b] : {std::pair{-1.0, -1.0}, std::pair{1.0, -1.0}, std::pair{1.0, 1.0}, std::pair{-1.0, 1.0}}) {
    scene.positions.push_back((tracker_from_projector * Eigen::Vector3d(a * half, b * half, depth)).cast<float>());
  }
  scene.triangles.push_back({first, first + 1, first + 2});
  scene.triangles.push_back({first, first + 2, first + 3});
  if (!scene.normals.empty()) scene.normals.resize(scene.positions.size(), Vec3f::UnitZ());
  if (!scene.colors.empty()) scene.colors.resize(scene.positions.size(), kDefaultColor);
  if (!scene.materials.empty()) scene.materials.resize(scene.positions.size(), kDefaultMaterial);
  scene.source_positions.clear();
}

VirtualTouches virtual_touches(const Mesh& scene, const ProjectorModel& projector, const TouchOptions& options) {
  if (options.grid_columns <= 0 || options.grid_rows <= 0) throw InvalidInput("the crosshair grid must be positive");
  if (!(options.noise >= 0) || !std::isfinite(options.noise)) throw InvalidInput("the touch noise must be 0 or more");
  const spatial::SurfaceQuery query(scene);
  struct Candidate {
    Eigen::Vector2d pixel;
    Eigen::Vector3d point;
  };
  std::vector<Candidate> candidates;
  for (int row = 0; row < options.grid_rows; ++row) {
    for (int column = 0; column < options.grid_columns; ++column) {
      const Eigen::Vector2d pixel(-0.5 + projector.width * (column + 0.5) / options.grid_columns,
                                  -0.5 + projector.height * (row + 0.5) / options.grid_rows);
      const std::optional<ProjectorRay> ray = projector.ray(pixel);
      if (!ray) continue;
      const std::optional<spatial::RayHit> hit = query.intersect(ray->origin.cast<float>(), ray->direction.cast<float>());
      if (!hit) continue;
      const Triangle& tri = scene.triangles[hit->face];
      const Vec3d a = scene.positions[tri[0]].cast<double>();
      const Vec3d normal = (scene.positions[tri[1]].cast<double>() - a).cross(scene.positions[tri[2]].cast<double>() - a).normalized();
      if (!(std::abs(normal.dot(ray->direction)) >= options.min_incidence_cos)) continue;
      // The exact spot on the ray (the float hit's distance along the double ray).
      const Eigen::Vector3d point = ray->origin + (hit->point.cast<double>() - ray->origin).dot(ray->direction) * ray->direction;
      candidates.push_back({pixel, point});
    }
  }
  VirtualTouches out;
  for (const Candidate& c : candidates) out.lit_points.push_back(c.point);
  if (candidates.empty() || options.count == 0) return out;

  // Farthest-point order from a random first crosshair, in the image and in depth together (each scaled to
  // its range): the touches spread over what is lit and over the depths of the scene, as a careful user's do.
  double near = std::numeric_limits<double>::infinity(), far = -near;
  for (const Candidate& c : candidates) {
    const double depth = (projector.projector_from_tracker * c.point).z();
    near = std::min(near, depth);
    far = std::max(far, depth);
  }
  const double pixel_scale = 1.0 / std::hypot(projector.width, projector.height);
  const double depth_scale = far > near ? 1.0 / (far - near) : 0.0;
  const auto spread_coordinates = [&](const Candidate& c) {
    return Eigen::Vector3d(c.pixel.x() * pixel_scale, c.pixel.y() * pixel_scale,
                           (projector.projector_from_tracker * c.point).z() * depth_scale);
  };
  std::vector<Eigen::Vector3d> coordinates;
  for (const Candidate& c : candidates) coordinates.push_back(spread_coordinates(c));
  std::mt19937_64 rng(options.seed);
  std::vector<double> nearest(candidates.size(), std::numeric_limits<double>::infinity());
  std::vector<std::size_t> chosen;
  std::size_t next = std::uniform_int_distribution<std::size_t>(0, candidates.size() - 1)(rng);
  while (chosen.size() < std::min(options.count, candidates.size())) {
    const std::size_t current = next;
    chosen.push_back(current);
    double farthest = -1;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      nearest[i] = std::min(nearest[i], (coordinates[i] - coordinates[current]).squaredNorm());
      if (nearest[i] > farthest) {
        farthest = nearest[i];
        next = i;
      }
    }
  }
  std::normal_distribution<double> normal(0.0, options.noise / std::sqrt(3.0));
  for (std::size_t i : chosen) {
    Touch t;
    t.pixel = candidates[i].pixel;
    Eigen::Vector3d error;
    for (int k = 0; k < 3; ++k) error[k] = normal(rng);
    t.tracker = candidates[i].point + error;
    out.touches.push_back(t);
    out.true_points.push_back(candidates[i].point);
  }
  return out;
}

}  // namespace scanpaint::projector
