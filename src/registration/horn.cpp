#include "registration/horn.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint::registration {
namespace {

struct WeightedSets {
  Vec3d from_centroid = Vec3d::Zero();
  Vec3d to_centroid = Vec3d::Zero();
  double weight_sum = 0;
  double from_spread = 0;  // sum w |from - centroid|^2
  double to_spread = 0;
};

WeightedSets check_and_centre(std::span<const Vec3d> from, std::span<const Vec3d> to, std::span<const double> weights,
                              const char* what) {
  const std::string name(what);
  if (from.size() != to.size()) {
    throw InvalidInput(name + ": " + std::to_string(from.size()) + " source points but " + std::to_string(to.size()) +
                       " target points");
  }
  if (!weights.empty() && weights.size() != from.size()) {
    throw InvalidInput(name + ": " + std::to_string(weights.size()) + " weights for " + std::to_string(from.size()) +
                       " pairs");
  }
  std::size_t positive = 0;
  WeightedSets sets;
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (!from[i].allFinite() || !to[i].allFinite()) {
      throw InvalidInput(name + ": pair " + std::to_string(i) + " has a non-finite coordinate");
    }
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!std::isfinite(w) || w < 0) {
      throw InvalidInput(name + ": weight " + std::to_string(i) + " is " + std::to_string(w) +
                         " (weights must be finite and non-negative)");
    }
    if (w > 0) ++positive;
    sets.weight_sum += w;
    sets.from_centroid += w * from[i];
    sets.to_centroid += w * to[i];
  }
  if (positive < 3) {
    throw InvalidInput(name + " needs at least 3 correspondence pairs with positive weight, got " +
                       std::to_string(positive));
  }
  sets.from_centroid /= sets.weight_sum;
  sets.to_centroid /= sets.weight_sum;
  double from_extent = 0, to_extent = 0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    sets.from_spread += w * (from[i] - sets.from_centroid).squaredNorm();
    sets.to_spread += w * (to[i] - sets.to_centroid).squaredNorm();
    from_extent = std::max(from_extent, from[i].cwiseAbs().maxCoeff());
    to_extent = std::max(to_extent, to[i].cwiseAbs().maxCoeff());
  }
  // Coincident means: spread lost in the rounding of the coordinates themselves.
  const double eps = 1e-12;
  if (!(sets.from_spread > eps * eps * from_extent * from_extent * sets.weight_sum)) {
    throw InvalidInput(name + ": the source points coincide (no spread about their centroid)");
  }
  if (!(sets.to_spread > eps * eps * to_extent * to_extent * sets.weight_sum)) {
    throw InvalidInput(name + ": the target points coincide (no spread about their centroid)");
  }
  return sets;
}

// Ratio of the two largest eigenvalues of a point set's scatter: zero for collinear points.
double planarity(std::span<const Vec3d> points, std::span<const double> weights, const Vec3d& centroid) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const Vec3d d = points[i] - centroid;
    scatter += w * d * d.transpose();
  }
  const Eigen::Vector3d eig =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter, Eigen::EigenvaluesOnly).eigenvalues();
  return eig(2) > 0 ? std::max(eig(1), 0.0) / eig(2) : 0.0;
}

}  // namespace

Similarity horn_similarity(std::span<const Vec3d> from, std::span<const Vec3d> to, std::span<const double> weights,
                           const HornOptions& options) {
  const WeightedSets sets = check_and_centre(from, to, weights, "Horn's method");
  // Relative thickness below ~1e-6 of the length: the points lie on a line as far as doubles can tell.
  constexpr double kCollinear = 1e-12;
  if (planarity(from, weights, sets.from_centroid) < kCollinear ||
      planarity(to, weights, sets.to_centroid) < kCollinear) {
    throw InvalidInput(
        "Horn's method: the correspondence points are collinear, so the rotation about their line is undetermined; "
        "add a pair off that line");
  }

  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();  // s(a, b) = sum w from'_a to'_b
  for (std::size_t i = 0; i < from.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    s += w * (from[i] - sets.from_centroid) * (to[i] - sets.to_centroid).transpose();
  }
  const double sxx = s(0, 0), sxy = s(0, 1), sxz = s(0, 2);
  const double syx = s(1, 0), syy = s(1, 1), syz = s(1, 2);
  const double szx = s(2, 0), szy = s(2, 1), szz = s(2, 2);
  Eigen::Matrix4d n;
  // clang-format off
  n << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,
       syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,
       szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,
       sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  // clang-format on
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(n);
  if (solver.info() != Eigen::Success) throw InvalidInput("Horn's method: the eigen-solve failed");
  const Eigen::Vector4d eig = solver.eigenvalues();  // ascending
  // A repeated top eigenvalue means two rotations fit equally well: the pairs do not pin the orientation.
  const double spread_scale = std::sqrt(sets.from_spread * sets.to_spread);
  if (!(eig(3) - eig(2) > 1e-12 * spread_scale)) {
    throw InvalidInput("Horn's method: the correspondence pairs do not determine a unique rotation");
  }
  const Eigen::Vector4d q = solver.eigenvectors().col(3);

  Similarity out;
  out.rotation = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
  if (options.estimate_scale) {
    double projected = 0;  // sum w to' . R from'
    for (std::size_t i = 0; i < from.size(); ++i) {
      const double w = weights.empty() ? 1.0 : weights[i];
      projected += w * (to[i] - sets.to_centroid).dot(out.rotation * (from[i] - sets.from_centroid));
    }
    out.scale = projected / sets.from_spread;
    if (!(out.scale > 0)) {
      throw InvalidInput("Horn's method: the best scale is not positive (the pairs look mirrored or unrelated)");
    }
  }
  out.translation = sets.to_centroid - out.scale * (out.rotation * sets.from_centroid);
  return out;
}

Similarity rough_alignment(std::span<const Vec3d> from, std::span<const Vec3d> to, std::span<const double> weights,
                           const Eigen::Quaterniond& rotation) {
  const WeightedSets sets = check_and_centre(from, to, weights, "rough alignment");
  Similarity out;
  out.scale = std::sqrt(sets.to_spread / sets.from_spread);
  out.rotation = rotation.normalized();
  out.translation = sets.to_centroid - out.scale * (out.rotation * sets.from_centroid);
  return out;
}

}  // namespace scanpaint::registration
