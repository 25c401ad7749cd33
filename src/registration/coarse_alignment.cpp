#include "registration/coarse_alignment.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

#include "core/errors.h"
#include "core/text.h"

namespace scanpaint::registration {
namespace {

struct Candidate {
  Similarity transform;
  double score = std::numeric_limits<double>::infinity();  // trimmed RMS, tracker units
};

// Eigenvectors as the columns of a rotation (determinant +1), largest eigenvalue last.
Eigen::Matrix3d principal_frame(const Eigen::Matrix3d& covariance) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  Eigen::Matrix3d frame = solver.eigenvectors();
  if (frame.determinant() < 0) frame.col(0) = -frame.col(0);
  return frame;
}

// The 24 signed permutation matrices with determinant +1 (the rotation group of the cube): every way of
// matching one principal frame to another when the axis order and directions are unreliable.
std::vector<Eigen::Matrix3d> cube_rotations() {
  std::vector<Eigen::Matrix3d> out;
  std::array<int, 3> perm{0, 1, 2};
  do {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d p = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) p(r, perm[static_cast<std::size_t>(r)]) = (signs >> r) & 1 ? -1.0 : 1.0;
      if (p.determinant() > 0) out.push_back(p);
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return out;
}

double trimmed_rms(std::vector<double>& distances, double fraction) {
  if (distances.empty()) return std::numeric_limits<double>::infinity();
  const auto keep =
      std::max<std::size_t>(1, static_cast<std::size_t>(fraction * static_cast<double>(distances.size())));
  std::nth_element(distances.begin(), distances.begin() + static_cast<std::ptrdiff_t>(keep - 1), distances.end());
  double sum2 = 0;
  for (std::size_t i = 0; i < keep; ++i) {
    if (!std::isfinite(distances[i])) return std::numeric_limits<double>::infinity();
    sum2 += distances[i] * distances[i];
  }
  return std::sqrt(sum2 / static_cast<double>(keep));
}

bool same_pose(const Similarity& a, const Similarity& b, const Vec3d& sample_centroid, double rotation_rad,
               double translation) {
  return a.rotation.angularDistance(b.rotation) < rotation_rad &&
         (a.apply(sample_centroid) - b.apply(sample_centroid)).norm() < translation;
}

// Sorts by score and removes every pose that repeats a better one.
void sort_and_dedupe(std::vector<Candidate>& candidates, const Vec3d& sample_centroid, double rotation_rad,
                     double translation) {
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  std::vector<Candidate> distinct;
  for (const Candidate& c : candidates) {
    const bool repeat = std::any_of(distinct.begin(), distinct.end(), [&](const Candidate& d) {
      return same_pose(c.transform, d.transform, sample_centroid, rotation_rad, translation);
    });
    if (!repeat) distinct.push_back(c);
  }
  candidates = std::move(distinct);
}

void validate(double scale, const CoarseOptions& options) {
  if (!(scale > 0) || !std::isfinite(scale)) {
    throw InvalidInput("automatic alignment needs a positive finite scale (mesh units per tracker unit), got " +
                       std::to_string(scale));
  }
  if (options.spread_rotations < 0 || options.rounds < 1 || options.iterations_per_round < 1 ||
      options.subset_size < 10 || options.polish_subset_size < 10 || options.polish_count < 1 ||
      options.keep_at_least < 1) {
    throw InvalidInput("automatic alignment: counts in CoarseOptions must be positive");
  }
  if (!(options.trim_fraction > 0 && options.trim_fraction <= 1)) {
    throw InvalidInput("automatic alignment: trim_fraction must be in (0, 1]");
  }
}

}  // namespace

std::vector<Eigen::Quaterniond> spread_rotations(int count) {
  std::vector<Eigen::Quaterniond> out;
  out.reserve(static_cast<std::size_t>(std::max(count, 0)));
  // Alexa's constants: phi = sqrt(2) and psi, the real root of psi^4 = psi + 4.
  const double phi = std::numbers::sqrt2;
  const double psi = 1.533751168755204288118041;
  for (int i = 0; i < count; ++i) {
    const double s = i + 0.5;
    const double r = std::sqrt(s / count);
    const double big_r = std::sqrt(1.0 - s / count);
    const double alpha = 2.0 * std::numbers::pi * s / phi;
    const double beta = 2.0 * std::numbers::pi * s / psi;
    out.emplace_back(r * std::sin(alpha), r * std::cos(alpha), big_r * std::sin(beta), big_r * std::cos(beta));
    out.back().normalize();
  }
  return out;
}

std::string ambiguity_message(const CoarseResult& result) {
  return "automatic alignment is ambiguous: " + std::to_string(std::max(result.equally_good, 2)) +
         " clearly different orientations fit about equally well (trimmed residual " +
         format_number(result.runner_up_trimmed_rms) + " vs " + format_number(result.trimmed_rms) +
         " tracker units, confidence " + format_number(result.confidence) +
         "); the object may be symmetric: give correspondence pairs";
}

CoarseResult coarse_align(const Registrar& registrar, std::span<const Vec3d> all_samples, double scale,
                          const CoarseOptions& options) {
  validate(scale, options);
  const ScreenedSamples screened = screen_samples(all_samples, options.screening);
  const std::span<const Vec3d> samples(screened.kept);
  const double noise_axis = options.expected_noise_tracker > 0 ? options.expected_noise_tracker / std::sqrt(3.0) : 0.0;
  require_spread_samples(samples, 10, true, 2.0 * noise_axis, "automatic alignment", options.min_thickness_relative);
  const double diagonal = registrar.diagonal();

  Vec3d centroid = Vec3d::Zero();
  for (const Vec3d& s : samples) centroid += s;
  centroid /= static_cast<double>(samples.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vec3d& s : samples) covariance += (s - centroid) * (s - centroid).transpose();
  covariance /= static_cast<double>(samples.size());

  // One pseudo-random order of the samples: the short ICPs use its head, the polishing a longer head.
  std::vector<Vec3d> shuffled(samples.begin(), samples.end());
  const std::size_t head = std::min(shuffled.size(), std::max(options.subset_size, options.polish_subset_size));
  std::mt19937_64 rng(options.seed);
  for (std::size_t i = 0; i < head; ++i) {
    std::uniform_int_distribution<std::size_t> pick(i, shuffled.size() - 1);
    std::swap(shuffled[i], shuffled[pick(rng)]);
  }
  const std::span<const Vec3d> subset(shuffled.data(), std::min(shuffled.size(), options.subset_size));
  const std::span<const Vec3d> polish_subset(shuffled.data(), std::min(shuffled.size(), options.polish_subset_size));

  std::vector<Eigen::Matrix3d> starts;
  const Eigen::Matrix3d sample_frame = principal_frame(covariance);
  const Eigen::Matrix3d mesh_frame = principal_frame(registrar.surface_covariance());
  for (const Eigen::Matrix3d& p : cube_rotations()) starts.push_back(mesh_frame * p * sample_frame.transpose());
  for (const Eigen::Quaterniond& q : spread_rotations(options.spread_rotations)) starts.push_back(q.toRotationMatrix());

  std::vector<Candidate> candidates;
  for (const Eigen::Matrix3d& r : starts) {
    Candidate c;
    c.transform.scale = scale;
    c.transform.rotation = Eigen::Quaterniond(r).normalized();
    c.transform.translation = registrar.surface_centroid() - scale * (c.transform.rotation * centroid);
    candidates.push_back(c);
  }
  CoarseResult result;
  result.candidates = static_cast<int>(candidates.size());
  result.rejected_samples = screened.rejected();
  result.warnings = screened.warnings;

  const double rotation_rad = options.distinct_rotation_deg * std::numbers::pi / 180.0;
  const double translation = options.distinct_translation_relative * diagonal;
  // Every step runs against the surface summary (a fixed-size point sample of the surface), so none of
  // them grows with the mesh: the rounds pair samples with summary points, the polish with the summary's
  // discs (point-to-plane), whose residuals follow the triangles closely enough to rank the poses and tell
  // an ambiguity; the caller's final ICP on the triangles starts from the best pose, converged already.
  const auto refine = [&](std::vector<Candidate>& set, std::span<const Vec3d> points, const IcpOptions& icp_options) {
    const auto one = [&](std::size_t i) {
      std::vector<double> distances;
      const IcpResult r = registrar.icp_on_summary(points, set[i].transform, icp_options, &distances);
      set[i].transform = r.mesh_from_tracker;
      set[i].score = trimmed_rms(distances, options.trim_fraction) / r.mesh_from_tracker.scale;
    };
    if (options.parallel) {
      tbb::parallel_for(std::size_t{0}, set.size(), one);
    } else {
      for (std::size_t i = 0; i < set.size(); ++i) one(i);
    }
  };

  // Rigid point-to-point steps first: the widest basin of convergence from a poor start.
  IcpOptions short_icp;
  short_icp.metric = IcpMetric::point_to_point;
  short_icp.estimate_scale = false;
  short_icp.convergence.max_iterations = options.iterations_per_round;
  short_icp.parallel = false;
  const int total_steps = options.rounds + 1;
  for (int round = 0; round < options.rounds; ++round) {
    report(options.progress, "automatic alignment", static_cast<double>(round) / total_steps);
    refine(candidates, subset, short_icp);
    sort_and_dedupe(candidates, centroid, rotation_rad, translation);
    if (round + 1 < options.rounds) {
      const std::size_t keep = std::max(options.keep_at_least, (candidates.size() + 1) / 2);
      if (candidates.size() > keep) candidates.resize(keep);
    }
  }

  // Polish the best few distinct poses on the longer subset, point-to-plane, and rank them there.
  report(options.progress, "automatic alignment", static_cast<double>(options.rounds) / total_steps);
  IcpOptions polish;
  polish.metric = IcpMetric::point_to_plane;
  polish.estimate_scale = options.refine_scale;
  polish.convergence.max_iterations = options.polish_iterations;
  polish.parallel = false;
  std::vector<Candidate> polished(
      candidates.begin(),
      candidates.begin() + static_cast<std::ptrdiff_t>(std::min(options.polish_count, candidates.size())));
  std::size_t next = polished.size();
  refine(polished, polish_subset, polish);
  sort_and_dedupe(polished, centroid, rotation_rad, translation);
  // Polishing can merge poses; keep going down the list until there is a runner-up to compare with.
  while (polished.size() < 2 && next < candidates.size()) {
    std::vector<Candidate> extra{candidates[next++]};
    refine(extra, polish_subset, polish);
    polished.push_back(extra.front());
    sort_and_dedupe(polished, centroid, rotation_rad, translation);
  }
  report(options.progress, "automatic alignment", 1.0);

  const Candidate& best = polished.front();
  result.mesh_from_tracker = best.transform;
  result.trimmed_rms = best.score;
  if (polished.size() > 1) {
    result.runner_up = polished[1].transform;
    result.runner_up_trimmed_rms = polished[1].score;
  }
  // Residuals below the tracker's own noise (per axis, the residual of a perfect fit) cannot tell poses
  // apart: exact samples of a faceted cylinder fit the best pose to 1e-5 and a turned one to the facets'
  // chord error, both far below what a real tracker resolves.
  const double noise_floor = options.expected_noise_tracker > 0 ? options.expected_noise_tracker / std::sqrt(3.0) : 0.0;
  const double r1 = std::max({best.score, noise_floor, 1e-300});
  const double r2 = result.runner_up_trimmed_rms;
  const double separation = std::isfinite(r2) ? std::clamp(1.0 - (r1 / r2) * (r1 / r2), 0.0, 1.0) : 1.0;
  const double fit =
      options.expected_noise_tracker > 0 ? std::min(1.0, 3.0 * options.expected_noise_tracker / r1) : 1.0;
  result.confidence = std::isfinite(best.score) ? separation * fit : 0.0;
  result.ambiguous = std::isfinite(r2) && r2 < options.ambiguity_ratio * r1;
  result.equally_good = static_cast<int>(std::count_if(polished.begin(), polished.end(), [&](const Candidate& c) {
    return std::isfinite(c.score) && c.score < options.ambiguity_ratio * r1;
  }));

  if (result.ambiguous) {
    result.warnings.push_back(ambiguity_message(result));
  } else if (result.confidence < options.low_confidence) {
    result.warnings.push_back("automatic alignment has low confidence (" + format_number(result.confidence) +
                              "): give correspondence pairs");
  }
  return result;
}

}  // namespace scanpaint::registration
