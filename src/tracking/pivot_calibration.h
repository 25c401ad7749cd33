#pragma once
// Stylus tip calibration by pivoting: the tip rests in a divot while the stylus is swung around it. Every
// pose then satisfies p_i + R_i * tip_offset = pivot, linear in (tip_offset, pivot); the least-squares
// solution gives the tip offset in the sensor frame (what the Fastrak's N command takes) and the divot's
// position in the tracker frame.

#include <Eigen/Core>
#include <cstddef>
#include <span>

#include "tracking/pose.h"

namespace scanpaint::tracking {

struct PivotOptions {
  //! Rounds of dropping poses whose residual exceeds trim_factor robust standard deviations (a tip that
  //! slipped), refitting after each; 0 keeps every pose.
  int max_trim_rounds = 2;
  double trim_factor = 3.0;
  //! Refuse poses that swing through less than this (the offset along an unvaried axis is not determined).
  double min_rotation_span_deg = 10.0;
};

struct PivotResult {
  Eigen::Vector3d tip_offset = Eigen::Vector3d::Zero();  //!< sensor frame, tracker units
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();       //!< tracker frame
  double rms = 0;                                        //!< of |p_i + R_i o - pivot| over the poses used
  double max_residual = 0;
  std::size_t poses = 0;  //!< given
  std::size_t used = 0;   //!< after trimming
  double rotation_span_deg = 0;  //!< largest angle between a pose's orientation and the first one's
  //! Smallest over largest singular value of the system: near 0 means some direction is barely determined.
  double conditioning = 0;
};

//! Throws InvalidInput for fewer than 4 poses, a non-finite pose, a rotation span below
//! min_rotation_span_deg, or a system too ill-conditioned to trust (conditioning < 1e-3).
PivotResult calibrate_pivot(std::span<const PoseSample> poses, const PivotOptions& options = {});

}  // namespace scanpaint::tracking
