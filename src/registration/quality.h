#pragma once
// The registration quality report: residual in tracker units and millimetres, inlier fraction, and plain
// warnings when the residual is well above the tracker's noise or too few samples lie on the surface.

#include <limits>
#include <string>
#include <vector>

#include "core/units.h"
#include "registration/icp.h"

namespace scanpaint::registration {

struct QualityOptions {
  //! The tracker's noise: the Polhemus Fastrak is accurate to about 0.03 in (paper §4.4).
  double tracker_noise_mm = 0.762;
  //! Warn when the RMS residual exceeds this multiple of the noise.
  double warn_factor = 2.0;
  //! Warn when fewer samples than this fraction lie within the inlier distance.
  double min_inlier_fraction = 0.8;
};

struct QualityReport {
  double rms = 0;                                            //!< tracker units
  double rms_mm = std::numeric_limits<double>::quiet_NaN();  //!< NaN when the tracker units are unknown
  double inlier_fraction = 0;
  std::vector<std::string> warnings;
};

//! Throws InvalidInput for a negative or non-finite noise or factor.
QualityReport assess_quality(const IcpResult& result, LengthUnit tracker_units, const QualityOptions& options = {});

}  // namespace scanpaint::registration
