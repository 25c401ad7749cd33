#pragma once
// REG.json: the result of `scanpaint register`, read back by the painter and the paint engine.
//
//   {
//     "mesh_from_tracker": [[r00, r01, r02, tx], [..], [..], [0, 0, 0, 1]],   (or 16 numbers, row-major)
//     "scale": 39.37, "rms": 0.021, "rms_mm": 0.53, "inlier_fraction": 0.98, "iterations": 7,
//     "converged": true, "method": "pairs+icp",
//     "timings_ms": {"pairs": 0.01, "coarse": 0, "icp": 4.2},
//     "tracker_units": "in", "mesh_units": "m", "confidence": 0.93, "ambiguous": false,
//     "rejected_samples": 0, "warnings": []
//   }
//
// mesh_from_tracker maps tracker points into mesh coordinates (p_mesh = M * p_tracker). rms is in tracker
// units; rms_mm is null when the tracker units are unknown; confidence is present only for automatic
// alignment. Only mesh_from_tracker is required on reading (a file from another tool may hold just the
// matrix): absent or null quality values read as unknown (NaN rms and inlier_fraction, 0 iterations, not
// converged, empty method).

#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/transform.h"
#include "core/units.h"

namespace scanpaint::registration {

struct RegistrationRecord {
  Similarity mesh_from_tracker;
  double rms = 0;                                            //!< tracker units, over the inlier samples; NaN: unknown
  double rms_mm = std::numeric_limits<double>::quiet_NaN();  //!< NaN when the tracker units are unknown
  double inlier_fraction = 0;                                //!< NaN: unknown (a file that did not say)
  int iterations = 0;
  bool converged = false;
  std::string method;                        //!< "pairs", "pairs+icp", "auto+icp", "icp", ...
  std::map<std::string, double> timings_ms;  //!< "pairs", "coarse", "icp" (and "index": spatial structures)
  LengthUnit tracker_units = LengthUnit::in;
  LengthUnit mesh_units = LengthUnit::unknown;
  std::optional<double> confidence;  //!< automatic alignment only, in [0, 1]
  //! An ambiguous automatic alignment whose best guess was accepted (a symmetric object).
  bool ambiguous = false;
  //! Samples left out before registering (non-finite, or far from every other).
  std::size_t rejected_samples = 0;
  std::vector<std::string> warnings;
};

//! The JSON text of a record (pretty-printed, numbers round-trip exactly).
std::string registration_to_json(const RegistrationRecord& record);
//! Writes REG.json atomically: on failure an existing file at path is left as it was. Throws IoError.
void write_registration(const RegistrationRecord& record, const std::filesystem::path& path);
//! Throws IoError naming the file (and the key, or the line for malformed JSON) when the file cannot be
//! read, is not JSON, lacks mesh_from_tracker (the only required key), has a mistyped or out-of-range value
//! (null means unknown for the optional quality fields), a scale disagreeing with the matrix, or a
//! mesh_from_tracker that is not a similarity.
RegistrationRecord read_registration(const std::filesystem::path& path);
//! As read_registration, from text; `name` is used in messages only.
RegistrationRecord parse_registration_json(std::string_view text, const std::filesystem::path& name);

}  // namespace scanpaint::registration
