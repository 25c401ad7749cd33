#pragma once
// Automatic coarse alignment from the stylus samples alone: no correspondence pairs, no hand alignment
// (beyond the paper, which needed both). Given the scale (from the units of both sides, or an estimate),
// start orientations are searched broadly: the 24 proper matchings of the samples' principal frame to the
// surface's principal frame, plus a super-Fibonacci spread of rotations over the whole sphere. Every start
// is refined by a short ICP on a subset of the samples; the worse half is dropped each round (successive
// halving), and the best few distinct poses are polished on a larger subset and ranked by trimmed residual.
//
// When the runner-up is nearly as good as the best (a symmetric object) the result is flagged ambiguous
// and the confidence is low: the caller should ask for correspondence pairs rather than trust a guess
// (register_samples and the wizard refuse it unless told to accept it).
//
// Before any step the samples are screened (sample_screening.h): non-finite samples and samples far from
// every other are left out and counted, and samples spanning no volume (a point, a line, a plane) are
// refused: without pairs the orientation cannot be found from them.

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/progress.h"
#include "core/transform.h"
#include "registration/icp.h"
#include "registration/sample_screening.h"

namespace scanpaint::registration {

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
  //! Ambiguous when the runner-up's trimmed residual is within this factor of the best one (or of the
  //! per-axis tracker noise, expected_noise_tracker / sqrt 3, when that is larger).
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
  //! Samples thinner than this fraction of their extent (RMS, along the principal axes) across their
  //! thinnest direction span no volume and are refused; so are samples thinner than twice the per-axis
  //! tracker noise (expected_noise_tracker / sqrt 3), when that is known.
  double min_thickness_relative = 0.01;
  ScreeningOptions screening;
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
  //! Distinct poses (best included) whose residual is within ambiguity_ratio of the best one.
  int equally_good = 1;
  int candidates = 0;
  //! Samples left out by the screening (non-finite, or far from every other); said in warnings too.
  std::size_t rejected_samples = 0;
  std::vector<std::string> warnings;
};

//! `count` near-uniform rotations over the whole sphere (a super-Fibonacci spiral, Alexa 2022), as unit
//! quaternions. Deterministic.
std::vector<Eigen::Quaterniond> spread_rotations(int count);

//! Automatic alignment refused for ambiguity: two or more clearly different orientations fit about equally
//! well. Thrown by register_samples and the wizard unless the caller accepts the best guess.
class AmbiguousAlignment : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

//! The message for an ambiguous result: names the ambiguity, the residuals and the confidence, and asks for
//! correspondence pairs.
std::string ambiguity_message(const CoarseResult& result);

//! Throws InvalidInput for a scale that is not positive and finite (scale = mesh units per tracker unit),
//! and, after screening, for fewer than 10 samples or samples at one point, on a line or in a plane.
//! Non-finite and far-off samples are left out (result.rejected_samples, warnings), not thrown.
CoarseResult coarse_align(const Registrar& registrar, std::span<const Vec3d> samples_tracker, double scale,
                          const CoarseOptions& options = {});

}  // namespace scanpaint::registration
