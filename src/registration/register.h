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
#include "registration/sample_screening.h"

namespace scanpaint::registration {

struct RegisterOptions {
  LengthUnit tracker_units = LengthUnit::in;
  //! The mesh's units when known (the file's, or the user's); unknown needs pairs for the scale.
  LengthUnit mesh_units = LengthUnit::unknown;
  IcpOptions icp;
  CoarseOptions coarse;
  QualityOptions quality;
  //! Warn when the scale from the pairs differs from the units' scale by more than this fraction.
  double scale_mismatch_warning = 0.02;
  ScreeningOptions screening;
  //! Without pairs, an ambiguous automatic alignment (a symmetric object) is refused (AmbiguousAlignment)
  //! unless this is set; then the best guess is returned with record.ambiguous and its confidence.
  bool accept_ambiguous = false;
};

//! The scale (mesh units per tracker unit) implied by the units, or nullopt when either is unknown.
std::optional<double> scale_from_units(LengthUnit tracker_units, LengthUnit mesh_units);

//! Registers samples (tracker units) to the registrar's mesh. First the samples are screened: non-finite
//! ones and ones far from every other are left out (record.rejected_samples, a warning). With pairs: Horn,
//! then ICP ("pairs+icp", or "pairs" when fewer than 3 samples remain). Without: automatic alignment, then
//! ICP ("auto+icp").
//! Throws InvalidInput when the pairs are degenerate (see horn_similarity); when there are no pairs and
//! fewer than 10 samples, or the scale cannot be known from the units; when the samples lie at one point or
//! on a line, or (without pairs) in a plane (see coarse_align; with pairs a flat patch is fine); and
//! AmbiguousAlignment when, without pairs, two or more clearly different orientations fit about equally
//! well and accept_ambiguous is not set.
RegistrationRecord register_samples(const Registrar& registrar, std::span<const Vec3d> samples_tracker,
                                    std::span<const CorrespondencePair> pairs, const RegisterOptions& options = {});

}  // namespace scanpaint::registration
