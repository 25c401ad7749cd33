#include "registration/quality.h"

#include <cmath>
#include <sstream>

#include "core/errors.h"

namespace scanpaint::registration {

QualityReport assess_quality(const IcpResult& result, LengthUnit tracker_units, const QualityOptions& options) {
  if (!(options.tracker_noise_mm > 0) || !std::isfinite(options.tracker_noise_mm)) {
    throw InvalidInput("quality report: tracker_noise_mm must be positive and finite");
  }
  if (!(options.warn_factor > 0) || !std::isfinite(options.warn_factor)) {
    throw InvalidInput("quality report: warn_factor must be positive and finite");
  }
  QualityReport report;
  report.rms = result.rms;
  report.inlier_fraction = result.inlier_fraction;
  const std::optional<double> metres = metres_per_unit(tracker_units);
  if (metres) report.rms_mm = result.rms * *metres * 1000.0;

  std::ostringstream out;
  out.precision(3);
  if (metres && report.rms_mm > options.warn_factor * options.tracker_noise_mm) {
    out << "RMS residual " << result.rms << " " << to_string(tracker_units) << " (" << report.rms_mm << " mm) is "
        << report.rms_mm / options.tracker_noise_mm << "x the tracker noise (" << options.tracker_noise_mm
        << " mm): the object may have moved, the samples may not be of this mesh, or the alignment is wrong";
    report.warnings.push_back(out.str());
    out.str("");
  }
  if (result.inlier_fraction < options.min_inlier_fraction) {
    out << "only " << 100.0 * result.inlier_fraction << "% of the samples lie within " << result.inlier_distance
        << " mesh units of the surface";
    report.warnings.push_back(out.str());
    out.str("");
  }
  if (!result.converged) {
    out << "ICP did not converge within " << result.iterations << " iterations";
    report.warnings.push_back(out.str());
  }
  return report;
}

}  // namespace scanpaint::registration
