#pragma once
// The whole registration as `scanpaint register` and the app run it: correspondence pairs (Horn's method)
// when given, otherwise automatic coarse alignment from the units of both sides; then ICP of the samples
// to the surface, and the quality report. Each step's time is measured here, in the process.

#include <span>

#include "core/units.h"
#include "registration/coarse_alignment.h"
#include "registration/icp.h"
#include "registration/pairs_csv.h"
#include "registration/quality.h"
#include "registration/registration_file.h"

namespace scanpaint {

struct RegisterOptions {
  LengthUnit tracker_units = LengthUnit::in;
  //! The mesh's units when known (the file's, or the user's); unknown needs pairs for the scale.
  LengthUnit mesh_units = LengthUnit::unknown;
  IcpOptions icp;
  CoarseOptions coarse;
  QualityOptions quality;
  //! Warn when the scale from the pairs differs from the units' scale by more than this fraction.
  double scale_mismatch_warning = 0.02;
};

//! The scale (mesh units per tracker unit) implied by the units, or nullopt when either is unknown.
std::optional<double> scale_from_units(LengthUnit tracker_units, LengthUnit mesh_units);

//! Registers samples (tracker units) to the registrar's mesh. With pairs: Horn, then ICP ("pairs+icp", or
//! "pairs" when there are fewer than 3 samples). Without: automatic alignment, then ICP ("auto+icp").
//! Throws InvalidInput when the pairs are degenerate (see horn_similarity), when there are neither pairs
//! nor enough samples, and when there are no pairs and the scale cannot be known from the units.
RegistrationRecord register_samples(const Registrar& registrar, std::span<const Vec3d> samples_tracker,
                                    std::span<const CorrespondencePair> pairs, const RegisterOptions& options = {});

}  // namespace scanpaint
