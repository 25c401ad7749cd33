#include "registration/register.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "core/errors.h"
#include "registration/horn.h"

namespace scanpaint::registration {
namespace {

class Stopwatch {
 public:
  double elapsed_ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace

std::optional<double> scale_from_units(LengthUnit tracker_units, LengthUnit mesh_units) {
  const auto tracker = metres_per_unit(tracker_units);
  const auto mesh = metres_per_unit(mesh_units);
  if (!tracker || !mesh) return std::nullopt;
  return *tracker / *mesh;
}

RegistrationRecord register_samples(const Registrar& registrar, std::span<const Vec3d> all_samples,
                                    std::span<const CorrespondencePair> pairs, const RegisterOptions& options) {
  RegistrationRecord record;
  record.tracker_units = options.tracker_units;
  record.mesh_units = options.mesh_units;
  record.timings_ms = {{"pairs", 0.0}, {"coarse", 0.0}, {"icp", 0.0}};
  const std::optional<double> unit_scale = scale_from_units(options.tracker_units, options.mesh_units);

  // Before any step: a glitch must not steer (or slow) anything below.
  const ScreenedSamples screened = screen_samples(all_samples, options.screening);
  const std::span<const Vec3d> samples(screened.kept);
  record.rejected_samples = screened.rejected();
  record.warnings = screened.warnings;
  // Twice the tracker's per-axis noise, in tracker units, when the units are known: samples no thicker
  // than that are flat as far as the tracker can tell.
  double noise_floor = 0;
  if (const auto metres = metres_per_unit(options.tracker_units)) {
    noise_floor = 2.0 * options.quality.tracker_noise_mm / (1000.0 * *metres) / std::sqrt(3.0);
  }
  Similarity initial;

  if (!pairs.empty()) {
    const Stopwatch watch;
    std::vector<Vec3d> tracker_points, mesh_points;
    for (const CorrespondencePair& p : pairs) {
      tracker_points.push_back(p.tracker);
      mesh_points.push_back(p.mesh);
    }
    initial = horn_similarity(tracker_points, mesh_points);
    record.timings_ms["pairs"] = watch.elapsed_ms();
    if (unit_scale && std::abs(initial.scale / *unit_scale - 1.0) > options.scale_mismatch_warning) {
      std::ostringstream out;
      out.precision(4);
      out << "the pairs give a scale of " << initial.scale << " mesh units per tracker unit, but the units ("
          << to_string(options.tracker_units) << " to " << to_string(options.mesh_units) << ") say " << *unit_scale;
      record.warnings.push_back(out.str());
    }
    if (samples.size() >= 3) {
      // A flat patch is fine for ICP once the pairs fixed the orientation; a point or a line is not.
      require_spread_samples(samples, 3, false, noise_floor, "registration", options.coarse.min_thickness_relative);
    }
    if (samples.size() < 3) {
      // Pairs alone: the residual is that of the pairs themselves.
      double sum2 = 0;
      for (std::size_t i = 0; i < pairs.size(); ++i)
        sum2 += (initial.apply(tracker_points[i]) - mesh_points[i]).squaredNorm();
      IcpResult from_pairs;
      from_pairs.mesh_from_tracker = initial;
      from_pairs.rms = std::sqrt(sum2 / static_cast<double>(pairs.size())) / initial.scale;
      from_pairs.inlier_fraction = 1.0;
      from_pairs.converged = true;
      const QualityReport quality = assess_quality(from_pairs, options.tracker_units, options.quality);
      record.mesh_from_tracker = initial;
      record.rms = quality.rms;
      record.rms_mm = quality.rms_mm;
      record.inlier_fraction = 1.0;
      record.converged = true;
      record.method = "pairs";
      record.warnings.insert(record.warnings.end(), quality.warnings.begin(), quality.warnings.end());
      return record;
    }
    record.method = "pairs+icp";
  } else {
    if (samples.size() < 10) {
      throw InvalidInput("registration without correspondence pairs needs at least 10 samples (got " +
                         std::to_string(samples.size()) +
                         (screened.rejected() ? " usable of " + std::to_string(all_samples.size()) : std::string()) +
                         "); give pairs (--pairs) or collect samples");
    }
    if (!unit_scale) {
      throw InvalidInput("no correspondence pairs were given and the " +
                         std::string(metres_per_unit(options.mesh_units) ? "tracker" : "mesh") +
                         " units are unknown: the scale between tracker and mesh must come from somewhere; give pairs "
                         "(--pairs) or the units (--mesh-units, --tracker-units)");
    }
    const Stopwatch watch;
    CoarseOptions coarse = options.coarse;
    if (!(coarse.expected_noise_tracker > 0)) {
      if (const auto metres = metres_per_unit(options.tracker_units)) {
        coarse.expected_noise_tracker = options.quality.tracker_noise_mm / (1000.0 * *metres);
      }
    }
    const CoarseResult found = coarse_align(registrar, samples, *unit_scale, coarse);
    record.timings_ms["coarse"] = watch.elapsed_ms();
    if (found.ambiguous && !options.accept_ambiguous) throw AmbiguousAlignment(ambiguity_message(found));
    record.ambiguous = found.ambiguous;
    initial = found.mesh_from_tracker;
    record.confidence = found.confidence;
    record.warnings.insert(record.warnings.end(), found.warnings.begin(), found.warnings.end());
    record.method = "auto+icp";
  }

  IcpOptions icp_options = options.icp;
  // Known units fix the scale when it did not come from pairs; pairs measured it, so ICP may refine it.
  if (pairs.empty()) icp_options.estimate_scale = false;
  const Stopwatch watch;
  const IcpResult refined = registrar.icp(samples, initial, icp_options);
  record.timings_ms["icp"] = watch.elapsed_ms();
  const QualityReport quality = assess_quality(refined, options.tracker_units, options.quality);
  record.mesh_from_tracker = refined.mesh_from_tracker;
  record.rms = quality.rms;
  record.rms_mm = quality.rms_mm;
  record.inlier_fraction = quality.inlier_fraction;
  record.iterations = refined.iterations;
  record.converged = refined.converged;
  record.warnings.insert(record.warnings.end(), quality.warnings.begin(), quality.warnings.end());
  return record;
}

}  // namespace scanpaint::registration
