#pragma once
// Stylus samples are screened before any registration step: a tracker glitch (a NaN, or a sample at 1e30
// or a few feet away) must not steer the search for the alignment, nor slow it down, and degenerate sets
// (one point, a line, a plane) are refused rather than registered with a warning.
//
// Wild samples are found radially, about the samples' coordinate-wise median m (robust to the glitches
// themselves): with d_i = |s_i - m| sorted and D their median, the bulk extends outwards from D until the
// first empty shell wider than gap_factor * D (1: as wide as the median distance); the samples beyond it
// are far from every other and are rejected, as long as they are few (at most max_rejected_fraction: a
// larger group is a part of the object, or the tracker is broken and no screening will save it).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/transform.h"

namespace scanpaint::registration {

struct ScreeningOptions {
  //! An empty radial shell wider than this multiple of the median distance to the median separates the
  //! bulk from wild samples.
  double gap_factor = 1.0;
  //! Never reject more than this fraction of the samples as far-off (non-finite ones always are).
  double max_rejected_fraction = 0.1;
};

struct ScreenedSamples {
  std::vector<Vec3d> kept;
  //! Index in the input of each kept sample.
  std::vector<std::size_t> kept_index;
  std::size_t rejected_non_finite = 0;
  std::size_t rejected_far = 0;
  //! One line per kind of rejection, empty when nothing was rejected.
  std::vector<std::string> warnings;
  std::size_t rejected() const { return rejected_non_finite + rejected_far; }
};

//! Drops non-finite samples and samples far from every other (see above). Never throws; an empty input
//! gives an empty result.
ScreenedSamples screen_samples(std::span<const Vec3d> samples, const ScreeningOptions& options = {});

//! How the samples spread: the square roots of their covariance's eigenvalues (RMS extent along the
//! principal axes), largest first.
Vec3d sample_spread(std::span<const Vec3d> samples);

enum class SampleShape { point, line, plane, volume };

//! The samples' shape: a point when the largest RMS extent is within `noise` (or exactly zero), a line when
//! the second is below max(relative * largest, noise), a plane when the third is. `noise` is the tracker's
//! per-axis noise (tracker units, 0 if unknown); relative defaults to 1%.
SampleShape classify_samples(std::span<const Vec3d> samples, double noise, double relative = 0.01);

//! Throws InvalidInput naming `what` when the samples are degenerate for it: fewer than `min_count`, all at
//! one point, on a line, or (when refuse_planar) in a plane. noise and relative as classify_samples.
void require_spread_samples(std::span<const Vec3d> samples, std::size_t min_count, bool refuse_planar, double noise,
                            const std::string& what, double relative = 0.01);

}  // namespace scanpaint::registration
