#pragma once
// What scanpaint's test OpenXR runtime (src/tracking/openxr_test_runtime/) plays: a motion file of poses,
// values and faults per script time, and the runtime manifest that names the runtime library and the file.
// The runtime reads the file itself (it links no scanpaint library); this side writes it, usually from the
// virtual world (virtual_world.h), so that the same strokes can be painted through OpenXR and the Fastrak.
//
// The file, line by line ('#' starts a comment):
//   scanpaint-openxr-motion 1
//   extensions NAME...              the extensions the runtime offers (without this line: all it knows)
//   profile USER_PATH PROFILE_PATH  the device at a top-level path and its active interaction profile
//   fault T KIND [RECOVER_S]        at script time T: stopping (the session stops; READY again RECOVER_S
//                                   after xrEndSession), exiting (stops, then EXITING), loss_pending (the
//                                   session is lost; xrGetSystem fails for RECOVER_S); default 0.2 s
//   frame T                         the lines below hold from script time T until the next frame changes them
//   pose PATH FLAGS PX PY PZ QX QY QZ QW   a pose binding path (metres; XrSpaceLocationFlags as a number)
//   value PATH V                    a float or boolean binding path (booleans 0 or 1)
// The script clock starts at the instance's first xrBeginSession.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tracking/virtual_world.h"

namespace scanpaint::tracking {

inline constexpr std::uint32_t kOpenXrOrientationValid = 0x1;
inline constexpr std::uint32_t kOpenXrPositionValid = 0x2;
inline constexpr std::uint32_t kOpenXrOrientationTracked = 0x4;
inline constexpr std::uint32_t kOpenXrPositionTracked = 0x8;
inline constexpr std::uint32_t kOpenXrAllLocationFlags = 0xF;

struct OpenXrMotionPose {
  std::string path;  //!< e.g. /user/hand/right/input/aim/pose
  std::uint32_t flags = kOpenXrAllLocationFlags;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  //! Device frame → space (OpenXR's device axes: -Z forward, +Y up).
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

struct OpenXrMotionFrame {
  double t_s = 0;
  std::vector<OpenXrMotionPose> poses;
  std::vector<std::pair<std::string, float>> values;
};

enum class OpenXrFaultKind { stopping, exiting, loss_pending };

struct OpenXrMotionFault {
  double at_s = 0;
  OpenXrFaultKind kind = OpenXrFaultKind::stopping;
  double recover_s = 0.2;
};

struct OpenXrMotion {
  //! Unset: the runtime offers every extension it knows.
  std::optional<std::vector<std::string>> extensions;
  //! Top-level user path → its active interaction profile.
  std::vector<std::pair<std::string, std::string>> profiles;
  std::vector<OpenXrMotionFault> faults;
  std::vector<OpenXrMotionFrame> frames;
};

//! The file's text. Throws InvalidInput for a path with white space, non-finite numbers or frames whose times
//! go backwards.
std::string format_openxr_motion(const OpenXrMotion& motion);
//! Writes the file (atomically: a temporary beside it, renamed). Throws IoError.
void write_openxr_motion(const OpenXrMotion& motion, const std::filesystem::path& path);
//! The runtime manifest (file_format_version 1.0.0): library_path the runtime library (absolute),
//! runtime.scanpaint_motion the motion file (absolute). Throws IoError.
void write_openxr_runtime_manifest(const std::filesystem::path& manifest, const std::filesystem::path& library,
                                   const std::filesystem::path& motion);

//! How the virtual world's stylus (and object sensor) become OpenXR devices.
struct OpenXrWorldOptions {
  double rate_hz = 240;
  //! Script time covered; 0: the world's script plus half a second.
  double duration_s = 0;
  //! The stylus: a hand (aim, grip and MX Ink tip poses) or a VIVE tracker role path (grip pose).
  std::string stylus_user_path = "/user/hand/right";
  std::string stylus_profile = "/interaction_profiles/valve/index_controller";
  //! The grip pose sits this far behind the tip along the stylus (the aim and tip poses are at the tip).
  double grip_behind_tip_m = 0.05;
  //! The object's sensor as a VIVE tracker at this role (e.g. "waist"); unset: none.
  std::optional<std::string> object_role;
  //! Script-time spans [from, to) in which the stylus poses carry these location flags instead (lost
  //! tracking: 0, or only one of the VALID bits) and a position 100 m away, so a leak shows.
  std::vector<std::pair<double, double>> lost_spans;
  std::uint32_t lost_flags = 0;
  std::vector<OpenXrMotionFault> faults;
  std::optional<std::vector<std::string>> extensions;
};

//! The analog value the world's stylus presses with at time t while pressed (0 when not): a slow wave in
//! 0.15..0.95, scaled per input (trigger 1, squeeze 0.8, MX Ink tip 0.9, MX Ink middle 0.7).
float openxr_world_force(double t_s, bool pressed, double scale);

//! The world's hand and object sensor as OpenXR poses: the tracker frame is the OpenXR space (same axes,
//! metres), and the device's -Z (forward) is the stylus's +X (the convention OpenXrSource undoes). Every
//! button path of the profiles carries the press: trigger/value, squeeze/value, tip_logitech/force and
//! cluster_middle_logitech/force the force, and every .../click path 0 or 1.
OpenXrMotion openxr_motion_from_world(const VirtualWorld& world, const OpenXrWorldOptions& options);

//! One line of the test runtime's locate log (the file $SCANPAINT_OPENXR_LOCATE_LOG names, written when its
//! instance is destroyed): one xrLocateSpace of an action space, in the order the runtime answered them.
struct OpenXrLocateRecord {
  std::string action;             //!< the action's name (OpenXrSource's: stylus_pose, object_pose)
  std::int64_t xr_time = 0;       //!< the time asked for, on the runtime's own clock
  std::int64_t monotonic_ns = 0;  //!< the CLOCK_MONOTONIC moment that time stands for (the runtime's conversion)
  std::int64_t answered_ns = 0;   //!< CLOCK_MONOTONIC when the runtime answered
  std::uint32_t flags = 0;        //!< XrSpaceLocationFlags answered
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};
//! Reads a locate log (empty when the file does not exist). Throws IoError naming the file and line for a
//! line that does not parse.
std::vector<OpenXrLocateRecord> read_openxr_locate_log(const std::filesystem::path& path);

}  // namespace scanpaint::tracking
