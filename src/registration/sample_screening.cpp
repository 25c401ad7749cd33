#include "registration/sample_screening.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/errors.h"
#include "core/text.h"

namespace scanpaint::registration {
namespace {

double median_of(std::vector<double> values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

}  // namespace

ScreenedSamples screen_samples(std::span<const Vec3d> samples, const ScreeningOptions& options) {
  ScreenedSamples out;
  std::vector<std::size_t> finite;
  finite.reserve(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].allFinite()) {
      finite.push_back(i);
    } else {
      ++out.rejected_non_finite;
    }
  }
  std::vector<bool> far(samples.size(), false);
  if (finite.size() >= 4) {
    Vec3d median = Vec3d::Zero();
    std::vector<double> coordinate(finite.size());
    for (int axis = 0; axis < 3; ++axis) {
      for (std::size_t k = 0; k < finite.size(); ++k) coordinate[k] = samples[finite[k]][axis];
      median[axis] = median_of(coordinate);
    }
    // stableNorm: a sample at 1e200 has a finite distance, not an overflow to infinity (either is far).
    std::vector<std::pair<double, std::size_t>> radial(finite.size());
    for (std::size_t k = 0; k < finite.size(); ++k) radial[k] = {(samples[finite[k]] - median).stableNorm(), finite[k]};
    std::sort(radial.begin(), radial.end());
    const std::size_t mid = radial.size() / 2;
    const double typical = radial[mid].first;
    const auto most = static_cast<std::size_t>(options.max_rejected_fraction * static_cast<double>(finite.size()));
    if (typical > 0) {
      for (std::size_t k = mid + 1; k < radial.size(); ++k) {
        if (radial[k].first - radial[k - 1].first > options.gap_factor * typical) {
          if (radial.size() - k <= most) {
            for (std::size_t j = k; j < radial.size(); ++j) far[radial[j].second] = true;
            out.rejected_far = radial.size() - k;
          }
          break;
        }
      }
    }
  }
  for (const std::size_t i : finite) {
    if (far[i]) continue;
    out.kept.push_back(samples[i]);
    out.kept_index.push_back(i);
  }
  if (out.rejected_non_finite > 0) {
    out.warnings.push_back(std::to_string(out.rejected_non_finite) + " of " + std::to_string(samples.size()) +
                           " samples were not finite (a tracker glitch) and were left out");
  }
  if (out.rejected_far > 0) {
    out.warnings.push_back(std::to_string(out.rejected_far) + " of " + std::to_string(samples.size()) +
                           " samples lay far from every other (a tracker glitch?) and were left out");
  }
  return out;
}

Vec3d sample_spread(std::span<const Vec3d> samples) {
  if (samples.empty()) return Vec3d::Zero();
  Vec3d centroid = Vec3d::Zero();
  for (const Vec3d& s : samples) centroid += s;
  centroid /= static_cast<double>(samples.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vec3d& s : samples) covariance += (s - centroid) * (s - centroid).transpose();
  covariance /= static_cast<double>(samples.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance, Eigen::EigenvaluesOnly);
  const Vec3d ascending = solver.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return {ascending[2], ascending[1], ascending[0]};
}

SampleShape classify_samples(std::span<const Vec3d> samples, double noise, double relative) {
  const Vec3d spread = sample_spread(samples);
  // Rounding leaves a residue of about 1e-16 of the coordinates' magnitude even for identical points.
  double magnitude = 0;
  for (const Vec3d& s : samples) magnitude = std::max(magnitude, s.cwiseAbs().maxCoeff());
  const double floor = std::max(noise, 1e-12 * magnitude);
  if (!(spread[0] > floor)) return SampleShape::point;
  const double thin = std::max(relative * spread[0], floor);
  if (spread[1] < thin) return SampleShape::line;
  if (spread[2] < thin) return SampleShape::plane;
  return SampleShape::volume;
}

void require_spread_samples(std::span<const Vec3d> samples, std::size_t min_count, bool refuse_planar, double noise,
                            const std::string& what, double relative) {
  if (samples.size() < min_count) {
    throw InvalidInput(what + " needs at least " + std::to_string(min_count) + " samples, got " +
                       std::to_string(samples.size()));
  }
  const SampleShape shape = classify_samples(samples, noise, relative);
  const Vec3d spread = sample_spread(samples);
  const std::string extents = " (RMS extents " + format_number(spread[0]) + ", " + format_number(spread[1]) + ", " +
                              format_number(spread[2]) + " tracker units)";
  switch (shape) {
    case SampleShape::point:
      throw InvalidInput(what + ": all " + std::to_string(samples.size()) +
                         " samples lie at one point" + extents +
                         ": run the stylus over the object while collecting");
    case SampleShape::line:
      throw InvalidInput(what + ": the samples lie on a line" + extents +
                         ": the rotation about it is undetermined; collect samples all over the object");
    case SampleShape::plane:
      if (refuse_planar) {
        throw InvalidInput(what + ": the samples lie in a plane" + extents +
                           ", spanning no volume: the orientation cannot be found from them; collect samples "
                           "all over the object or give correspondence pairs");
      }
      break;
    case SampleShape::volume:
      break;
  }
}

}  // namespace scanpaint::registration
