#include "registration/icp.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"
#include "registration/horn.h"
#include "spatial/triangle_distance.h"

namespace scanpaint::registration {
namespace {

constexpr std::uint32_t kNoFace = std::numeric_limits<std::uint32_t>::max();

struct Correspondence {
  Vec3d sample_mesh = Vec3d::Zero();  // the sample under the current transform
  Vec3d surface = Vec3d::Zero();      // its closest point on the mesh
  Vec3d normal = Vec3d::Zero();       // unit normal there (zero if none)
  double distance = std::numeric_limits<double>::infinity();
  bool valid = false;
};

void validate_samples(std::span<const Vec3d> samples, const Similarity& initial) {
  if (samples.size() < 3) {
    throw InvalidInput("ICP needs at least 3 samples, got " + std::to_string(samples.size()));
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!samples[i].allFinite()) throw InvalidInput("ICP: sample " + std::to_string(i) + " is not finite");
  }
  if (!(initial.scale > 0) || !std::isfinite(initial.scale) || !initial.translation.allFinite() ||
      !initial.rotation.coeffs().allFinite() || !(initial.rotation.norm() > 0.5)) {
    throw InvalidInput("ICP: the initial transform is not a valid similarity");
  }
}

void validate_options(const IcpOptions& o) {
  if (o.convergence.max_iterations < 0) throw InvalidInput("ICP: max_iterations must be >= 0");
  if (!(o.robust_cutoff > 0)) throw InvalidInput("ICP: robust_cutoff must be positive");
  if (!(o.min_cutoff_relative >= 0)) throw InvalidInput("ICP: min_cutoff_relative must be >= 0");
  if (!(o.max_correspondence_distance > 0)) throw InvalidInput("ICP: max_correspondence_distance must be positive");
  if (!(o.max_step_rotation_rad > 0) || !(o.max_step_scale > 0) || !(o.max_scale_change > 0)) {
    throw InvalidInput("ICP: step caps must be positive");
  }
}

// Closest points for every sample, exactly, and fast on the second and later iterations:
//  - each sample's previous closest triangle bounds its new distance, shrinking Embree's search sphere;
//  - once the steps are small, each sample caches every triangle within d + 2m of its position o (d its
//    distance there, m a margin). While the sample stays within m of o, its closest triangle is in that set
//    (distance is 1-Lipschitz: the best triangle is within D(p) <= d + m of p, so within d + 2m of o), and
//    the lookup costs a handful of triangle tests instead of a BVH traversal.
class CorrespondenceFinder {
 public:
  static constexpr std::size_t kCacheCapacity = 24;
  // Beyond this margin (a fraction of the diagonal) the triangles within d + 2m rarely fit the capacity.
  static constexpr double kMaxCacheMargin = 0.004;

  CorrespondenceFinder(const Registrar& registrar, std::span<const Vec3d> samples, double max_distance, bool parallel)
      : registrar_(registrar),
        max_distance_(static_cast<float>(std::min(max_distance, 1e30))),
        parallel_(parallel),
        order_(spatial_order(samples)),
        last_face_(samples.size(), kNoFace),
        cache_origin_(samples.size(), Vec3f::Zero()),
        cache_margin_(samples.size(), -1.0f),
        cache_size_(samples.size(), 0),
        cache_faces_(samples.size() * kCacheCapacity),
        cache_distances_(samples.size() * kCacheCapacity) {}

  //! Whether a cache margin is small enough to be worth building caches for.
  static bool caches_at(double margin, double diagonal) { return margin <= kMaxCacheMargin * diagonal; }

  //! cache_margin > 0 lets samples set up caches valid for moves up to that distance (mesh units). With
  //! stride k > 1 only every k-th sample in spatial order is paired (an even spread over the surface); the
  //! others are marked invalid.
  void find(std::span<const Vec3d> samples, const Similarity& transform, double cache_margin,
            std::vector<Correspondence>& out, std::size_t stride = 1) {
    const auto margin = static_cast<float>(cache_margin);
    const auto body = [&](std::size_t begin, std::size_t end) {
      Scratch scratch;
      std::uint32_t neighbour_face = kNoFace;
      for (std::size_t j = begin; j < end; ++j) {
        const std::uint32_t i = order_[j];
        if (j % stride != 0) {
          out[i].sample_mesh = transform.apply(samples[i]);
          out[i].valid = false;
          out[i].distance = std::numeric_limits<double>::infinity();
          continue;
        }
        one(i, transform.apply(samples[i]), margin, neighbour_face, scratch, out[i]);
        neighbour_face = last_face_[i];
      }
    };
    if (parallel_ && samples.size() > 1024) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples.size(), 512),
                        [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
    } else {
      body(0, samples.size());
    }
  }

 private:
  struct Scratch {
    std::vector<std::uint32_t> faces;
    std::vector<float> distances;
  };

  spatial::TrianglePoint distance_to(std::uint32_t face, const Vec3f& p) const {
    const Mesh& mesh = registrar_.mesh();
    const Triangle& t = mesh.triangles[face];
    return spatial::closest_point_on_triangle(p, mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]);
  }

  // On an edge or a vertex the face is an arbitrary pick among those meeting there, and its normal is not
  // the direction to the sample; the distance field's gradient (sample - surface) / distance is, whichever
  // face was picked. Inside a face both agree, and the face normal stays defined for samples on the surface.
  void set(Correspondence& c, std::uint32_t face, const Vec3f& surface_point, float u, float v) const {
    c.valid = true;
    c.surface = surface_point.cast<double>();
    const Vec3d offset = c.sample_mesh - c.surface;
    c.distance = offset.norm();
    constexpr float kEdge = 1e-6f;
    const bool interior = u > kEdge && v > kEdge && 1.0f - u - v > kEdge;
    c.normal = registrar_.face_normals()[face].cast<double>();
    if ((!interior || c.normal.squaredNorm() == 0) && c.distance > 1e-9 * registrar_.diagonal()) {
      c.normal = offset / c.distance;
    }
  }

  // Samples in Morton order: neighbours in the list are neighbours in space, so consecutive BVH traversals
  // share cache lines, and a sample without a previous face can borrow its predecessor's as a bound.
  static std::vector<std::uint32_t> spatial_order(std::span<const Vec3d> samples) {
    Eigen::AlignedBox3d box;
    for (const Vec3d& p : samples) box.extend(p);
    const double extent = std::max(box.sizes().maxCoeff(), 1e-300);
    const auto spread = [](std::uint64_t x) {  // 21 bits to every third of 63
      x &= 0x1fffff;
      x = (x | x << 32) & 0x1f00000000ffffULL;
      x = (x | x << 16) & 0x1f0000ff0000ffULL;
      x = (x | x << 8) & 0x100f00f00f00f00fULL;
      x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
      x = (x | x << 2) & 0x1249249249249249ULL;
      return x;
    };
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Vec3d q = (samples[i] - box.min()) * (2097151.0 / extent);
      keyed[i] = {spread(static_cast<std::uint64_t>(q.x())) | spread(static_cast<std::uint64_t>(q.y())) << 1 |
                      spread(static_cast<std::uint64_t>(q.z())) << 2,
                  static_cast<std::uint32_t>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    std::vector<std::uint32_t> order(samples.size());
    for (std::size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
    return order;
  }

  void one(std::size_t i, const Vec3d& sample_mesh, float margin, std::uint32_t neighbour_face, Scratch& scratch,
           Correspondence& c) {
    c.sample_mesh = sample_mesh;
    const Vec3f p = sample_mesh.cast<float>();
    const float moved = (p - cache_origin_[i]).norm();
    if (cache_margin_[i] >= 0 && moved <= cache_margin_[i]) {
      // The cache is sorted by distance from its origin o, and |p - f| >= |o - f| - |p - o|: once that
      // lower bound passes the best distance so far, no later face can be closer. Late in ICP p has moved
      // micrometres from o, so the loop stops after the first face or two.
      const std::uint32_t* faces = &cache_faces_[i * kCacheCapacity];
      const float* origin_distances = &cache_distances_[i * kCacheCapacity];
      std::uint32_t best_face = last_face_[i];
      spatial::TrianglePoint best = distance_to(best_face, p);
      double best_distance = std::sqrt(best.distance_squared);
      for (std::uint8_t k = 0; k < cache_size_[i]; ++k) {
        const double lower = (static_cast<double>(origin_distances[k]) - moved) * (1.0 - 1e-5) - 1e-30;
        if (lower > best_distance) break;
        if (faces[k] == best_face) continue;
        const spatial::TrianglePoint candidate = distance_to(faces[k], p);
        if (candidate.distance_squared < best.distance_squared) {
          best = candidate;
          best_face = faces[k];
          best_distance = std::sqrt(best.distance_squared);
        }
      }
      if (best_distance <= max_distance_) {
        last_face_[i] = best_face;
        set(c, best_face, best.point, best.u, best.v);
        return;
      }
    }
    cache_margin_[i] = -1.0f;

    float bound = max_distance_;
    const std::uint32_t prior_face = last_face_[i] != kNoFace ? last_face_[i] : neighbour_face;
    if (prior_face != kNoFace) {
      const auto prior = static_cast<float>(std::sqrt(distance_to(prior_face, p).distance_squared));
      bound = std::min(bound, prior * (1.0f + 1e-5f) + 1e-30f);
    }
    const spatial::SurfaceQuery& surface = registrar_.surface();
    // On a dense mesh (tens of millions of triangles) the faces within d + 2m are far more than a cache
    // holds: gathering them would cost more than the bounded query it was meant to save. The disc of that
    // radius on the surface, over the mean triangle area, estimates their number.
    const float radius = bound + 2.0f * margin;
    const bool few_enough =
        3.14159265f * radius * radius <= static_cast<float>(kCacheCapacity * registrar_.mean_triangle_area());
    const bool cache = margin > 0 && caches_at(margin, registrar_.diagonal()) && last_face_[i] != kNoFace &&
                       std::isfinite(bound) && few_enough;
    if (cache) {
      // One traversal gathers every face within bound + 2m with its distance: the closest one, and the
      // cache around it (kept sorted by distance).
      scratch.faces.clear();
      scratch.distances.clear();
      surface.faces_within(p, (bound + 2.0f * margin) * (1.0f + 1e-4f) + 1e-30f, scratch.faces, &scratch.distances);
      if (!scratch.faces.empty()) {
        const auto nearest =
            std::min_element(scratch.distances.begin(), scratch.distances.end()) - scratch.distances.begin();
        const std::uint32_t face = scratch.faces[static_cast<std::size_t>(nearest)];
        const spatial::TrianglePoint hit = distance_to(face, p);
        const float distance = static_cast<float>(std::sqrt(hit.distance_squared));
        if (distance <= max_distance_) {
          last_face_[i] = face;
          set(c, face, hit.point, hit.u, hit.v);
          // A little slack over d + 2m covers the float rounding of the distances.
          const float keep = (distance + 2.0f * margin) * (1.0f + 1e-4f) + 1e-30f;
          std::uint8_t kept = 0;
          bool fits = true;
          std::uint32_t* faces = &cache_faces_[i * kCacheCapacity];
          float* origin_distances = &cache_distances_[i * kCacheCapacity];
          for (std::size_t k = 0; k < scratch.faces.size(); ++k) {
            if (scratch.distances[k] > keep) continue;
            if (kept == kCacheCapacity) {
              fits = false;
              break;
            }
            // Insertion into the sorted cache: a couple of dozen entries at most.
            std::uint8_t at = kept++;
            while (at > 0 && origin_distances[at - 1] > scratch.distances[k]) {
              faces[at] = faces[at - 1];
              origin_distances[at] = origin_distances[at - 1];
              --at;
            }
            faces[at] = scratch.faces[k];
            origin_distances[at] = scratch.distances[k];
          }
          if (fits) {
            cache_size_[i] = kept;
            cache_origin_[i] = p;
            cache_margin_[i] = margin;
          }
          return;
        }
      }
    }
    std::optional<spatial::ClosestPoint> hit = surface.closest_point(p, bound);
    if (!hit && bound < max_distance_) hit = surface.closest_point(p, max_distance_);
    if (!hit) {
      c.valid = false;
      c.distance = std::numeric_limits<double>::infinity();
      last_face_[i] = kNoFace;
      return;
    }
    last_face_[i] = hit->face;
    set(c, hit->face, hit->point, hit->u, hit->v);
  }

  const Registrar& registrar_;
  float max_distance_;
  bool parallel_;
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> last_face_;
  std::vector<Vec3f> cache_origin_;
  std::vector<float> cache_margin_;  // < 0: no cache
  std::vector<std::uint8_t> cache_size_;
  std::vector<std::uint32_t> cache_faces_;  // per sample, sorted by distance from the cache origin
  std::vector<float> cache_distances_;      // those distances
};

struct RobustStats {
  double cutoff = 0;  // Tukey cut-off, mesh units
  double rms = 0;     // over inliers, mesh units
  std::size_t inliers = 0;
};

RobustStats robust_stats(const std::vector<Correspondence>& pairs, const IcpOptions& options, double diagonal,
                         std::vector<double>& scratch) {
  scratch.clear();
  for (const Correspondence& c : pairs) {
    if (c.valid) scratch.push_back(c.distance);
  }
  RobustStats stats;
  if (scratch.empty()) return stats;
  const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  // Distances are |Gaussian| for samples on the surface: sigma = median / 0.6745.
  const double sigma = 1.4826 * *mid;
  stats.cutoff = std::max(options.robust_cutoff * sigma, options.min_cutoff_relative * diagonal);
  double sum2 = 0;
  for (const Correspondence& c : pairs) {
    if (c.valid && c.distance <= stats.cutoff) {
      sum2 += c.distance * c.distance;
      ++stats.inliers;
    }
  }
  stats.rms = stats.inliers ? std::sqrt(sum2 / static_cast<double>(stats.inliers)) : 0.0;
  return stats;
}

double tukey_weight(double distance, double cutoff) {
  if (!(distance < cutoff)) return 0.0;
  const double r = distance / cutoff;
  const double a = 1.0 - r * r;
  return a * a;
}

Eigen::Quaterniond rotation_from_vector(const Vec3d& omega) {
  const double angle = omega.norm();
  if (angle < 1e-300) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega / angle));
}

// One Gauss-Newton step of the linearized point-to-plane energy, as a similarity about the weighted
// centroid of the current points. nullopt when the pairs do not constrain the step (too few inliers).
std::optional<Similarity> point_to_plane_step(const std::vector<Correspondence>& pairs, double cutoff,
                                              const IcpOptions& options, bool with_scale) {
  Vec3d centroid = Vec3d::Zero();
  double weight_sum = 0;
  std::size_t used = 0;
  for (const Correspondence& c : pairs) {
    if (!c.valid || c.normal.squaredNorm() == 0) continue;
    const double w = tukey_weight(c.distance, cutoff);
    if (w <= 0) continue;
    centroid += w * c.sample_mesh;
    weight_sum += w;
    ++used;
  }
  const int unknowns = with_scale ? 7 : 6;
  if (used < static_cast<std::size_t>(unknowns) || !(weight_sum > 0)) return std::nullopt;
  centroid /= weight_sum;
  double spread = 0;
  for (const Correspondence& c : pairs) {
    if (!c.valid) continue;
    const double w = tukey_weight(c.distance, cutoff);
    spread += w * (c.sample_mesh - centroid).squaredNorm();
  }
  // Lever arms divided by their RMS length keep the rotation and scale columns on the scale of the
  // translation ones, so the normal equations stay well conditioned in any unit.
  const double lever = std::sqrt(std::max(spread / weight_sum, 1e-300));

  // Rows sqrt(w) [J | r], then H = A^T A and g = A^T b in one blocked product: several times faster than
  // summing thousands of 7x7 outer products one by one.
  Eigen::Matrix<double, Eigen::Dynamic, 8> rows(static_cast<Eigen::Index>(used), 8);
  Eigen::Index row = 0;
  for (const Correspondence& c : pairs) {
    if (!c.valid || c.normal.squaredNorm() == 0) continue;
    const double w = tukey_weight(c.distance, cutoff);
    if (w <= 0) continue;
    const double root_w = std::sqrt(w);
    const Vec3d arm = (c.sample_mesh - centroid) / lever;
    rows.block<1, 3>(row, 0) = root_w * arm.cross(c.normal).transpose();
    rows.block<1, 3>(row, 3) = root_w * c.normal.transpose();
    rows(row, 6) = with_scale ? root_w * c.normal.dot(arm) : 0.0;
    rows(row, 7) = root_w * c.normal.dot(c.sample_mesh - c.surface);
    ++row;
  }
  const Eigen::Matrix<double, 8, 8> products = rows.transpose() * rows;
  Eigen::Matrix<double, 7, 7> h = products.topLeftCorner<7, 7>();
  const Eigen::Matrix<double, 7, 1> g = products.block<7, 1>(0, 7);
  if (!with_scale) h(6, 6) = 1.0;
  // A whisper of damping keeps flat or rotationally symmetric patches (a null space) from blowing up.
  const double damping = 1e-9 * h.diagonal().maxCoeff();
  h.diagonal().array() += damping;
  const Eigen::Matrix<double, 7, 1> x = h.ldlt().solve(-g);
  if (!x.allFinite()) return std::nullopt;

  Vec3d omega = x.segment<3>(0) / lever;
  const double omega_norm = omega.norm();
  if (omega_norm > options.max_step_rotation_rad) omega *= options.max_step_rotation_rad / omega_norm;
  const double sigma = std::clamp(x(6) / lever, -options.max_step_scale, options.max_step_scale);

  Similarity step;
  step.scale = with_scale ? std::exp(sigma) : 1.0;
  step.rotation = rotation_from_vector(omega);
  // p' = s R (p - c) + c + tau
  step.translation = centroid + x.segment<3>(3) - step.scale * (step.rotation * centroid);
  return step;
}

std::optional<Similarity> point_to_point_step(const std::vector<Correspondence>& pairs, double cutoff, bool with_scale,
                                              std::vector<Vec3d>& from, std::vector<Vec3d>& to,
                                              std::vector<double>& weights) {
  from.clear();
  to.clear();
  weights.clear();
  for (const Correspondence& c : pairs) {
    if (!c.valid) continue;
    const double w = tukey_weight(c.distance, cutoff);
    if (w <= 0) continue;
    from.push_back(c.sample_mesh);
    to.push_back(c.surface);
    weights.push_back(w);
  }
  try {
    return horn_similarity(from, to, weights, HornOptions{with_scale});
  } catch (const InvalidInput&) {
    return std::nullopt;  // too few or degenerate inliers: reported as not converged
  }
}

}  // namespace

std::vector<double> surface_distances(const spatial::SurfaceQuery& surface, std::span<const Vec3d> samples_tracker,
                                      const Similarity& mesh_from_tracker, double max_distance) {
  std::vector<double> out(samples_tracker.size(), std::numeric_limits<double>::infinity());
  const auto limit = static_cast<float>(std::min(max_distance, 1e30));
  for (std::size_t i = 0; i < samples_tracker.size(); ++i) {
    const Vec3d p = mesh_from_tracker.apply(samples_tracker[i]);
    if (const auto hit = surface.closest_point(p.cast<float>(), limit)) out[i] = (p - hit->point.cast<double>()).norm();
  }
  return out;
}

Registrar::Registrar(const Mesh& mesh) : mesh_(mesh) {
  compute_surface_data();
  surface_ = std::make_unique<spatial::SurfaceQuery>(mesh_);
}

Registrar::~Registrar() = default;

void Registrar::compute_surface_data() {
  const std::size_t n = mesh_.positions.size();
  face_normals_.assign(mesh_.triangles.size(), Vec3f::Zero());
  Aabb box;
  double area_sum = 0;
  Vec3d first = Vec3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (std::size_t f = 0; f < mesh_.triangles.size(); ++f) {
    const Triangle& t = mesh_.triangles[f];
    for (const std::uint32_t i : t) {
      if (i >= n) {
        throw InvalidInput("registration mesh: triangle " + std::to_string(f) + " has vertex index " +
                           std::to_string(i) + " out of range (" + std::to_string(n) + " vertices)");
      }
    }
    const Vec3d a = mesh_.positions[t[0]].cast<double>();
    const Vec3d b = mesh_.positions[t[1]].cast<double>();
    const Vec3d c = mesh_.positions[t[2]].cast<double>();
    if (!a.allFinite() || !b.allFinite() || !c.allFinite()) {
      throw InvalidInput("registration mesh: triangle " + std::to_string(f) + " has a non-finite vertex");
    }
    for (const std::uint32_t i : t) box.extend(mesh_.positions[i]);
    const Vec3d cross = (b - a).cross(c - a);
    const double area = 0.5 * cross.norm();
    if (area > 0) face_normals_[f] = (cross / (2.0 * area)).cast<float>();
    // Exact moments of a uniform density on the triangle: E[x] = s/3, E[x x^T] = (sum v v^T + s s^T) / 12.
    const Vec3d s = a + b + c;
    area_sum += area;
    first += area * s / 3.0;
    second += area * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose()) / 12.0;
  }
  if (!(area_sum > 0)) throw InvalidInput("registration mesh has no triangle of positive area");
  diagonal_ = box.diagonal();
  std::size_t positive = 0;
  for (const Vec3f& normal : face_normals_) positive += normal.squaredNorm() > 0 ? 1 : 0;
  mean_triangle_area_ = area_sum / static_cast<double>(std::max<std::size_t>(positive, 1));

  // The surface summary: walk the faces accumulating area and drop a point every area_sum / N, at a
  // pseudo-random place (a hash of its number, so the summary is deterministic) in the current triangle.
  summary_points_.clear();
  summary_normals_.clear();
  summary_points_.reserve(kSummaryPoints);
  summary_normals_.reserve(kSummaryPoints);
  const double step = area_sum / static_cast<double>(kSummaryPoints);
  double next = 0.5 * step, accumulated = 0;
  const auto unit_hash = [](std::uint64_t x) {  // splitmix64, to [0, 1)
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return static_cast<double>(x >> 11) * 0x1.0p-53;
  };
  for (std::size_t f = 0; f < mesh_.triangles.size() && summary_points_.size() < kSummaryPoints; ++f) {
    if (face_normals_[f].squaredNorm() == 0) continue;
    const Triangle& t = mesh_.triangles[f];
    const Vec3d a = mesh_.positions[t[0]].cast<double>();
    const Vec3d b = mesh_.positions[t[1]].cast<double>();
    const Vec3d c = mesh_.positions[t[2]].cast<double>();
    accumulated += 0.5 * (b - a).cross(c - a).norm();
    while (next <= accumulated && summary_points_.size() < kSummaryPoints) {
      const std::uint64_t k = summary_points_.size();
      const double r1 = std::sqrt(unit_hash(2 * k)), r2 = unit_hash(2 * k + 1);
      summary_points_.push_back(((1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c).cast<float>());
      summary_normals_.push_back(face_normals_[f]);
      next += step;
    }
  }
  summary_index_ = PointIndex(summary_points_);
  summary_spacing_ = std::sqrt(step);
  surface_centroid_ = first / area_sum;
  surface_covariance_ = second / area_sum - surface_centroid_ * surface_centroid_.transpose();
}

void Registrar::refit() {
  compute_surface_data();
  surface_->refit();
}

IcpResult Registrar::icp(std::span<const Vec3d> samples, const Similarity& initial, const IcpOptions& options,
                         std::vector<double>* distances) const {
  validate_samples(samples, initial);
  validate_options(options);
  const double diagonal = diagonal_;
  CorrespondenceFinder finder(*this, samples, options.max_correspondence_distance, options.parallel);
  std::vector<Correspondence> pairs(samples.size());
  double cache_margin = 0;  // set from the size of the last step
  std::vector<double> scratch;
  std::vector<Vec3d> from, to;
  std::vector<double> weights;

  IcpResult result;
  result.mesh_from_tracker = initial;
  result.mesh_from_tracker.rotation.normalize();
  double previous_rms = -1;
  bool evaluated_at_result = false;
  RobustStats stats;
  // Three phases. Far from the solution, shrinking the samples onto a patch of the surface lowers the
  // residual more than aligning them does, so the first steps are rigid; then the scale joins in; and
  // while the steps are large, a quarter of the samples (evenly spread) steers as well as all of them for
  // a quarter of the cost. All samples take over once the steps are small enough for the caches, so the
  // large first scale step is taken on the subset too.
  enum class Phase { rigid, scaled, all };
  constexpr std::size_t kCoarseStride = 4;
  constexpr int kMaxPhaseIterations = 15;
  const bool subsample = samples.size() >= 2000;
  Phase phase = Phase::rigid;
  int phase_iterations = 0;
  double phase_rms = -1;  // the previous residual within the current phase
  const auto next_phase = [&] {
    phase = phase == Phase::rigid && options.estimate_scale && subsample ? Phase::scaled : Phase::all;
    phase_iterations = 0;
    phase_rms = -1;
  };
  const int max_iterations = options.convergence.max_iterations;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    report(options.progress, "icp", static_cast<double>(iteration) / max_iterations);
    if (phase != Phase::all && iteration + 1 == max_iterations) next_phase();  // the last pass sees every sample
    const bool partial = subsample && phase != Phase::all;
    finder.find(samples, result.mesh_from_tracker, cache_margin, pairs, partial ? kCoarseStride : 1);
    stats = robust_stats(pairs, options, diagonal, scratch);
    evaluated_at_result = !partial;
    // previous_rms is set only by steps of the last phase (every sample, the full model).
    if (phase == Phase::all && previous_rms >= 0 &&
        std::abs(previous_rms - stats.rms) <= options.convergence.relative_rms * stats.rms) {
      result.converged = true;
      break;
    }

    const bool with_scale = options.estimate_scale && phase != Phase::rigid;
    previous_rms = phase == Phase::all ? stats.rms : -1.0;
    std::optional<Similarity> step = options.metric == IcpMetric::point_to_plane
                                         ? point_to_plane_step(pairs, stats.cutoff, options, with_scale)
                                         : point_to_point_step(pairs, stats.cutoff, with_scale, from, to, weights);
    if (!step) break;  // too few inliers to go on: not converged
    // Keep the total scale change within max_scale_change of the initial scale.
    const double new_scale = step->scale * result.mesh_from_tracker.scale;
    const double clamped_scale = std::clamp(new_scale, initial.scale / (1.0 + options.max_scale_change),
                                            initial.scale * (1.0 + options.max_scale_change));
    if (clamped_scale != new_scale) {
      // Rescale about the samples' centroid, so the clamp does not also shift them.
      Vec3d centroid = Vec3d::Zero();
      for (const Correspondence& c : pairs) centroid += c.sample_mesh;
      centroid /= static_cast<double>(pairs.size());
      const Vec3d image = step->apply(centroid);
      step->scale *= clamped_scale / new_scale;
      step->translation = image - step->scale * (step->rotation * centroid);
    }
    result.mesh_from_tracker = *step * result.mesh_from_tracker;
    result.mesh_from_tracker.rotation.normalize();
    ++result.iterations;
    evaluated_at_result = false;

    // The step's size, measured where the samples are: rotation angle, motion of their centroid, scale,
    // and the largest motion of any sample (which sizes the correspondence caches for the next steps).
    Vec3d centroid = Vec3d::Zero();
    double largest_move = 0;
    for (const Correspondence& c : pairs) {
      centroid += c.sample_mesh;
      largest_move = std::max(largest_move, (step->apply(c.sample_mesh) - c.sample_mesh).squaredNorm());
    }
    centroid /= static_cast<double>(pairs.size());
    largest_move = std::sqrt(largest_move);
    // Steps shrink geometrically near convergence, so 1.5 times the last one bounds the motion still to come;
    // the floor keeps a slightly larger next step from voiding every cache. Caching during large steps would
    // only gather many triangles for caches that are soon invalid.
    const bool small_step = CorrespondenceFinder::caches_at(1.5 * largest_move, diagonal);
    cache_margin = small_step ? std::max(1.5 * largest_move, 2e-4 * diagonal) : 0.0;
    if (phase != Phase::all) {
      // A phase ends when its steps are small, when its residual stops improving (a rigid fit cannot
      // mend a wrong scale), or after kMaxPhaseIterations.
      const bool stalled = phase_rms >= 0 && stats.rms > 0.999 * phase_rms;
      phase_rms = stats.rms;
      if (small_step || stalled || ++phase_iterations >= kMaxPhaseIterations) next_phase();
      continue;
    }
    const double angle = step->rotation.angularDistance(Eigen::Quaterniond::Identity());
    const double moved = (step->apply(centroid) - centroid).norm();
    const double scaled = std::abs(step->scale - 1.0);
    if (angle <= options.convergence.rotation_rad && moved <= options.convergence.translation_relative * diagonal &&
        scaled <= options.convergence.scale_relative) {
      result.converged = true;
      break;
    }
  }
  // The reported residuals are those of the returned transform, not of the one before the last step.
  if (!evaluated_at_result) {
    finder.find(samples, result.mesh_from_tracker, 0.0, pairs);
    stats = robust_stats(pairs, options, diagonal, scratch);
  }
  if (distances) {
    distances->resize(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) (*distances)[i] = pairs[i].distance;
  }
  report(options.progress, "icp", 1.0);
  result.rms_mesh = stats.rms;
  result.rms = stats.rms / result.mesh_from_tracker.scale;
  result.inlier_distance = stats.cutoff;
  result.inlier_fraction = static_cast<double>(stats.inliers) / static_cast<double>(samples.size());
  return result;
}

IcpResult Registrar::icp_on_summary(std::span<const Vec3d> samples, const Similarity& initial,
                                    const IcpOptions& options, std::vector<double>* distances) const {
  validate_samples(samples, initial);
  validate_options(options);
  const double diagonal = diagonal_;
  std::vector<Correspondence> pairs(samples.size());
  std::vector<double> scratch;
  std::vector<Vec3d> from, to;
  std::vector<double> weights;
  const float max_distance = static_cast<float>(std::min(options.max_correspondence_distance, 1e30));
  const bool surfels = options.metric == IcpMetric::point_to_plane;
  const auto find = [&](const Similarity& transform) {
    for (std::size_t i = 0; i < samples.size(); ++i) {
      Correspondence& c = pairs[i];
      c.sample_mesh = transform.apply(samples[i]);
      const PointIndex::Nearest hit = summary_index_.nearest(c.sample_mesh.cast<float>());
      c.surface = summary_points_[hit.index].cast<double>();
      c.normal = summary_normals_[hit.index].cast<double>();
      const Vec3d offset = c.sample_mesh - c.surface;
      if (surfels) {
        // The distance to the summary point's disc (its share of the surface, flat): across the disc
        // it is the height above the tangent plane, the distance to the triangles up to the curvature
        // over the disc, and not the summary's spacing as the point distance would be.
        const double height = c.normal.dot(offset);
        const double beyond = std::max(0.0, (offset - height * c.normal).norm() - summary_spacing_);
        c.distance = std::sqrt(height * height + beyond * beyond);
      } else {
        c.distance = offset.norm();
      }
      c.valid = std::isfinite(c.distance) && c.distance <= max_distance;
    }
  };
  IcpResult result;
  result.mesh_from_tracker = initial;
  result.mesh_from_tracker.rotation.normalize();
  RobustStats stats;
  for (int iteration = 0; iteration < options.convergence.max_iterations; ++iteration) {
    find(result.mesh_from_tracker);
    stats = robust_stats(pairs, options, diagonal, scratch);
    std::optional<Similarity> step =
        options.metric == IcpMetric::point_to_plane
            ? point_to_plane_step(pairs, stats.cutoff, options, options.estimate_scale)
            : point_to_point_step(pairs, stats.cutoff, options.estimate_scale, from, to, weights);
    if (!step) break;
    const double new_scale = step->scale * result.mesh_from_tracker.scale;
    const double clamped = std::clamp(new_scale, initial.scale / (1.0 + options.max_scale_change),
                                      initial.scale * (1.0 + options.max_scale_change));
    Vec3d centroid = Vec3d::Zero();
    for (const Correspondence& c : pairs) centroid += c.sample_mesh;
    centroid /= static_cast<double>(pairs.size());
    if (clamped != new_scale) {  // rescale about the samples' centroid, as icp() does
      const Vec3d image = step->apply(centroid);
      step->scale *= clamped / new_scale;
      step->translation = image - step->scale * (step->rotation * centroid);
    }
    result.mesh_from_tracker = *step * result.mesh_from_tracker;
    result.mesh_from_tracker.rotation.normalize();
    ++result.iterations;
    const double angle = step->rotation.angularDistance(Eigen::Quaterniond::Identity());
    if (angle <= options.convergence.rotation_rad &&
        (step->apply(centroid) - centroid).norm() <= options.convergence.translation_relative * diagonal &&
        std::abs(step->scale - 1.0) <= options.convergence.scale_relative) {
      result.converged = true;
      break;
    }
  }
  find(result.mesh_from_tracker);
  stats = robust_stats(pairs, options, diagonal, scratch);
  if (distances) {
    distances->resize(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) (*distances)[i] = pairs[i].valid ? pairs[i].distance : std::numeric_limits<double>::infinity();
  }
  result.rms_mesh = stats.rms;
  result.rms = stats.rms / result.mesh_from_tracker.scale;
  result.inlier_distance = stats.cutoff;
  result.inlier_fraction = static_cast<double>(stats.inliers) / static_cast<double>(samples.size());
  return result;
}

IcpResult Registrar::reregister(std::span<const Vec3d> samples, const IcpOptions& options) {
  if (!current_) throw InvalidInput("re-registration needs a previous registration (none is current)");
  IcpResult result = icp(samples, *current_, options);
  current_ = result.mesh_from_tracker;
  return result;
}

IcpResult icp(const Mesh& mesh, std::span<const Vec3d> samples, const Similarity& initial, const IcpOptions& options) {
  const Registrar registrar(mesh);
  return registrar.icp(samples, initial, options);
}

}  // namespace scanpaint::registration
