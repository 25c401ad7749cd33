#pragma once
// One tracker sample, as every pose source delivers it and as POSES.csv stores it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>

namespace scanpaint::tracking {

//! Bits of PoseSample::status. The low byte is the device's own error or warning code (for the Fastrak the
//! record header's third byte when it is not a space), 0 when the device reported none.
namespace pose_status {
inline constexpr std::uint32_t kDeviceCodeMask = 0xFFu;
//! The pose was re-expressed relative to an object-mounted reference sensor (see object_reference.h).
inline constexpr std::uint32_t kRelativeToReference = 1u << 8;
//! The reference sensor's newest sample was older than allowed when this one was re-expressed.
inline constexpr std::uint32_t kReferenceStale = 1u << 9;
//! The reference sensor's sample carried a device error code.
inline constexpr std::uint32_t kReferenceDeviceError = 1u << 10;
//! Smoothed by the One Euro filter.
inline constexpr std::uint32_t kFiltered = 1u << 11;
//! PoseSample::force holds a reading (a force-sensing tip, an analog trigger); without it force means nothing.
inline constexpr std::uint32_t kForce = 1u << 12;
//! Extrapolated to a later time by PosePrediction (the cursor's pose, never painted by default).
inline constexpr std::uint32_t kPredicted = 1u << 13;

inline constexpr std::uint32_t device_code(std::uint32_t status) { return status & kDeviceCodeMask; }
}  // namespace pose_status

struct PoseSample {
  //! Seconds since the source started (live sources) or as recorded (replay).
  double t_s = 0;
  //! 1-based station (sensor) number; the stylus is station 1 unless configured otherwise.
  int station = 1;
  //! Stylus tip (or sensor, without a tip offset) position in the tracker frame, in the source's units.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  //! Rotation from the sensor frame to the tracker frame; the stylus points along the sensor's +X axis.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  bool pressed = false;
  //! Tip force or analog button, 0 (none) to 1 (full), for the brush's pressure curve; a reading only when
  //! status has pose_status::kForce (0 from devices that have no force sensor).
  float force = 0;
  //! pose_status bits.
  std::uint32_t status = 0;
  //! When the host had the whole sample (the last byte of a serial record, a datagram, a replay tick).
  std::chrono::steady_clock::time_point received{};
};

//! A rigid transform: p_out = orientation * p_in + position. A PoseSample's pose maps sensor coordinates into
//! tracker coordinates.
struct RigidPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  static RigidPose of(const PoseSample& sample) { return {sample.position, sample.orientation}; }
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return orientation * p + position; }
  RigidPose inverse() const {
    const Eigen::Quaterniond inv = orientation.conjugate();
    return {-(inv * position), inv};
  }
  //! (this ∘ other)(p) = this(other(p)).
  RigidPose operator*(const RigidPose& other) const {
    return {apply(other.position), (orientation * other.orientation).normalized()};
  }
};

//! The stylus direction (the sensor's +X axis) in the tracker frame.
inline Eigen::Vector3d stylus_direction(const PoseSample& sample) {
  return sample.orientation * Eigen::Vector3d::UnitX();
}

}  // namespace scanpaint::tracking
