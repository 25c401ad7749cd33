#pragma once
// Automatic coarse alignment from the stylus samples alone: no correspondence pairs, no hand alignment
// (beyond the paper, which needed both). Given the scale (from the units of both sides, or an estimate),
// start orientations are searched broadly: the 24 proper matchings of the samples' principal frame to the
// surface's principal frame, plus a super-Fibonacci spread of rotations over the whole sphere. Every start
// is refined by a short ICP on a subset of the samples; the worse half is dropped each round (successive
// halving), and the best few distinct poses are polished on a larger subset and ranked by trimmed residual.
//
// When the runner-up is nearly as good as the best (a symmetric object) the result is flagged ambiguous
// and the confidence is low: the caller should ask for correspondence pairs rather than trust a guess.

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/progress.h"
#include "core/transform.h"
#include "registration/icp.h"

namespace scanpaint {

struct CoarseOptions {
  //! Rotations spread over the sphere, on top of the 24 principal-frame starts.
  int spread_rotations = 64;
  //! Samples used by the short ICPs (a fixed pseudo-random subset).
  std::size_t subset_size = 256;
  //! Successive-halving rounds, and ICP iterations per round.
  int rounds = 4;
  int iterations_per_round = 4;
  //! Never keep fewer distinct poses than this between rounds.
  std::size_t keep_at_least = 6;
  //! Distinct poses polished at the end (point-to-plane, on a larger subset) and ranked there.
  std::size_t polish_count = 3;
  std::size_t polish_subset_size = 1000;
  int polish_iterations = 8;
  //! The trimmed residual is the RMS of the best trim_fraction of the sample distances.
  double trim_fraction = 0.85;
  //! Ambiguous when the runner-up's trimmed residual is within this factor of the best one.
  double ambiguity_ratio = 1.5;
  //! Poses closer than this (rotation, and translation as a fraction of the mesh diagonal) are the same.
  double distinct_rotation_deg = 10.0;
  double distinct_translation_relative = 0.05;
  //! Tracker noise in tracker units (0 = unknown). A best fit far above it lowers the confidence.
  double expected_noise_tracker = 0.0;
  //! Below this confidence the result says to give correspondence pairs.
  double low_confidence = 0.5;
  //! The given scale is only an estimate: let the polishing ICP refine it.
  bool refine_scale = false;
  std::uint64_t seed = 1;
  bool parallel = true;
  const Progress* progress = nullptr;
};

struct CoarseResult {
  Similarity mesh_from_tracker;
  //! Trimmed RMS residual over the polishing subset, tracker units.
  double trimmed_rms = 0;
  //! The best pose distinct from the chosen one, when any.
  std::optional<Similarity> runner_up;
  double runner_up_trimmed_rms = std::numeric_limits<double>::infinity();
  //! In [0, 1]: separation from the runner-up times fit against the expected noise.
  double confidence = 0;
  bool ambiguous = false;
  int candidates = 0;
  std::vector<std::string> warnings;
};

//! `count` near-uniform rotations over the whole sphere (a super-Fibonacci spiral, Alexa 2022), as unit
//! quaternions. Deterministic.
std::vector<Eigen::Quaterniond> spread_rotations(int count);

//! Throws InvalidInput for fewer than 10 samples, a non-finite sample, or a scale that is not positive and
//! finite (scale = mesh units per tracker unit).
CoarseResult coarse_align(const Registrar& registrar, std::span<const Vec3d> samples_tracker, double scale,
                          const CoarseOptions& options = {});

}  // namespace scanpaint
