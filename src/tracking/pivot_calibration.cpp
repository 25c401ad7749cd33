#include "tracking/pivot_calibration.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/errors.h"

namespace scanpaint::tracking {
namespace {

constexpr double kMinConditioning = 1e-3;

struct Fit {
  Eigen::Vector3d offset;
  Eigen::Vector3d pivot;
  double conditioning;
};

Fit solve(std::span<const PoseSample> poses, const std::vector<std::size_t>& use) {
  const auto n = static_cast<Eigen::Index>(use.size());
  Eigen::MatrixXd a(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const PoseSample& s = poses[use[static_cast<std::size_t>(i)]];
    a.block<3, 3>(3 * i, 0) = s.orientation.normalized().toRotationMatrix();
    a.block<3, 3>(3 * i, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(3 * i) = -s.position;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd x = svd.solve(b);
  const auto& sv = svd.singularValues();
  return {x.head<3>(), x.tail<3>(), sv[0] > 0 ? sv[sv.size() - 1] / sv[0] : 0.0};
}

double residual(const PoseSample& s, const Fit& fit) {
  return (s.position + s.orientation.normalized() * fit.offset - fit.pivot).norm();
}

}  // namespace

PivotResult calibrate_pivot(std::span<const PoseSample> poses, const PivotOptions& options) {
  if (poses.size() < 4) {
    throw InvalidInput("pivot calibration needs at least 4 poses, got " + std::to_string(poses.size()));
  }
  PivotResult result;
  result.poses = poses.size();
  const Eigen::Quaterniond first = poses.front().orientation.normalized();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const PoseSample& s = poses[i];
    if (!s.position.allFinite() || !s.orientation.coeffs().allFinite() || s.orientation.norm() < 0.5) {
      throw InvalidInput("pivot calibration: pose " + std::to_string(i) + " is not finite");
    }
    result.rotation_span_deg =
        std::max(result.rotation_span_deg, first.angularDistance(s.orientation.normalized()) * 180.0 / std::numbers::pi);
  }
  if (result.rotation_span_deg < options.min_rotation_span_deg) {
    throw InvalidInput("pivot calibration: the poses swing through only " + std::to_string(result.rotation_span_deg) +
                       " degrees; pivot the stylus through at least " + std::to_string(options.min_rotation_span_deg));
  }

  std::vector<std::size_t> use(poses.size());
  for (std::size_t i = 0; i < use.size(); ++i) use[i] = i;
  Fit fit = solve(poses, use);
  for (int round = 0; round < options.max_trim_rounds; ++round) {
    std::vector<double> r;
    r.reserve(use.size());
    for (std::size_t i : use) r.push_back(residual(poses[i], fit));
    std::vector<double> sorted = r;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    // 1.4826 * median: a robust standard deviation that the slipped poses themselves cannot inflate.
    const double threshold = options.trim_factor * 1.4826 * sorted[sorted.size() / 2];
    std::vector<std::size_t> kept;
    for (std::size_t k = 0; k < use.size(); ++k) {
      if (r[k] <= threshold) kept.push_back(use[k]);
    }
    if (kept.size() == use.size() || kept.size() < 4) break;
    use = std::move(kept);
    fit = solve(poses, use);
  }
  if (fit.conditioning < kMinConditioning) {
    throw InvalidInput("pivot calibration: the poses do not determine the tip (conditioning " +
                       std::to_string(fit.conditioning) + "); swing the stylus about more than one axis");
  }
  double sum_sq = 0;
  for (std::size_t i : use) {
    const double e = residual(poses[i], fit);
    sum_sq += e * e;
    result.max_residual = std::max(result.max_residual, e);
  }
  result.tip_offset = fit.offset;
  result.pivot = fit.pivot;
  result.used = use.size();
  result.rms = std::sqrt(sum_sq / static_cast<double>(use.size()));
  result.conditioning = fit.conditioning;
  return result;
}

}  // namespace scanpaint::tracking
