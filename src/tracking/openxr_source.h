#pragma once
// Poses from an OpenXR runtime through the Khronos loader (libopenxr_loader): a controller held as the
// stylus, a VIVE tracker, or the Logitech MX Ink stylus with its tip force; optionally a VIVE tracker on the
// object as the reference sensor.
//
//  [X] Headless sessions (XR_MND_headless): nothing is rendered, the painter keeps drawing on the monitor.
//      The runtime must offer XR_MND_headless and XR_KHR_convert_timespec_time (the poses' time), or the
//      source fails saying which is missing.
//  [ ] A session bound to the painter's OpenGL context (for runtimes without XR_MND_headless): not
//      supported. It needs the painter's context, a frame loop (xrWaitFrame/xrBeginFrame/xrEndFrame) and a
//      swapchain, which belong to the painter, not to a pose source; SteamVR and Meta's PC runtime are
//      therefore not usable today, Monado (headless) is.
//  [X] Stylus: a hand's aim or grip pose (khr/simple_controller, valve/index_controller,
//      oculus/touch_controller and, when offered, logitech/mx_ink_stylus_logitech bindings), a VIVE tracker
//      role's grip pose (XR_HTCX_vive_tracker_interaction), or the MX Ink's tip_logitech, aim or grip pose
//      (XR_LOGITECH_mx_ink_stylus_interaction, named by string: not in the 1.0.20 headers).
//  [X] Object reference: a VIVE tracker role's grip pose, delivered as `reference_station` (2).
//  [X] Paint button and force: an analog input gives PoseSample::force (trigger value, MX Ink tip or middle
//      force, 0..1) and `pressed` at press_threshold; a click input gives `pressed` and force 0.
//  [X] Positions in metres in the chosen reference space (STAGE by default, LOCAL). The stylus points along
//      the sensor's +X axis in scanpaint; OpenXR devices point along their -Z (aim, MX Ink tip), so the
//      sample's orientation is the device's times openxr_device_from_sensor() (a turn of +90 degrees about
//      the device's Y: sensor +X = device -Z, sensor +Y = device +Y, sensor +Z = device +X). Grip and VIVE
//      tracker poses get the same turn; their real pointing direction depends on how the stylus is held or
//      mounted, which the pivot calibration's tip offset absorbs.
//  [X] A pose without both ORIENTATION_VALID and POSITION_VALID gives no sample (OpenXrStats::tracking_lost);
//      an inactive pose action (no device bound) none either (OpenXrStats::inactive).
//  [X] Session state: begins on READY; STOPPING → xrEndSession, LOSS_PENDING → session destroyed, EXITING →
//      session destroyed: status `disconnected` and a new session is tried every retry_interval; an
//      instance loss (XR_ERROR_INSTANCE_LOST, INSTANCE_LOSS_PENDING) makes a new instance.
//  [X] No runtime (the loader cannot find or load one): status `failed`, naming xrCreateInstance's result.
//  [X] Time: each round locates at the runtime's XrTime of the host's now (CLOCK_MONOTONIC through
//      xrConvertTimespecTimeToTimeKHR); PoseSample::t_s is that moment, `received` when the round had the
//      pose (and inputs) in hand, so a sample's age counts the runtime's calls (BM_OpenXrSampleAge).
//  [ ] Haptics, the MX Ink's other buttons, dock state and double taps: not read.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tracking/pose_source.h"

namespace scanpaint::tracking {

enum class OpenXrStylusDevice {
  controller,    //!< a hand's controller (any of the generic profiles)
  vive_tracker,  //!< a VIVE tracker by role
  mx_ink,        //!< the Logitech MX Ink stylus in a hand
};
enum class OpenXrHand { left, right };
enum class OpenXrPose {
  aim,   //!< the pointing ray (controllers, MX Ink)
  grip,  //!< the held object's pose (controllers, MX Ink; always for a VIVE tracker)
  tip,   //!< the MX Ink's tip_logitech pose (MX Ink only)
};
enum class OpenXrButton {
  trigger,  //!< trigger/value (select/click on khr/simple; the MX Ink's middle force)
  squeeze,  //!< squeeze/value, squeeze/click (select/click on khr/simple; the MX Ink's front button)
  select,   //!< select/click on khr/simple, trigger/click on Index, trigger/value on Touch and trackers
  tip,      //!< the MX Ink's tip force (MX Ink only)
};
enum class OpenXrSpace { stage, local };

//! The 13 roles of XR_HTCX_vive_tracker_interaction revision 1 (handheld_object, left_foot, ..., keyboard)
//! and the 4 of revision 3 (left_wrist, right_wrist, left_ankle, right_ankle).
bool is_vive_tracker_role(std::string_view role);

struct OpenXrConfig {
  OpenXrStylusDevice stylus = OpenXrStylusDevice::controller;
  //! The hand holding the controller or MX Ink.
  OpenXrHand hand = OpenXrHand::right;
  //! Controllers: aim or grip; MX Ink: tip, aim or grip; VIVE tracker: grip (the only pose it has).
  OpenXrPose pose = OpenXrPose::aim;
  //! The stylus tracker's role (vive_tracker only).
  std::string stylus_tracker_role = "handheld_object";
  //! The object's VIVE tracker role; unset: no object reference.
  std::optional<std::string> object_tracker_role;
  OpenXrButton button = OpenXrButton::trigger;
  //! An analog input at or above this counts as pressed.
  float press_threshold = 0.05f;
  //! Sync and locate this often (Hz).
  double poll_rate_hz = 250;
  OpenXrSpace space = OpenXrSpace::stage;
  int stylus_station = 1;
  int reference_station = 2;
  //! How often a new session (or instance) is tried after a loss.
  std::chrono::milliseconds retry_interval{1000};
  std::size_t queue_capacity = 1024;
};

//! Throws InvalidInput naming the setting that is unusable (a pose or button the device does not have, an
//! unknown tracker role, the same role for stylus and object, a rate or threshold out of range, equal or
//! non-positive stations).
void validate_openxr_config(const OpenXrConfig& config);

//! The top-level user path of the stylus ("/user/hand/right", "/user/vive_tracker_htcx/role/waist").
std::string openxr_stylus_user_path(const OpenXrConfig& config);

//! sensor → device: the turn that makes the device's -Z (forward) the sensor's +X. A sample's orientation is
//! device_to_space * openxr_device_from_sensor().
Eigen::Quaterniond openxr_device_from_sensor();

//! "XR_ERROR_RUNTIME_UNAVAILABLE" for -51, from the 1.0.20 headers; "XrResult(-12345)" for others.
std::string openxr_result_name(std::int32_t result);

struct OpenXrStats {
  std::uint64_t ticks = 0;           //!< sync-and-locate rounds of a focused session
  std::uint64_t tracking_lost = 0;   //!< poses located without both VALID bits (per station per round)
  std::uint64_t inactive = 0;        //!< poses whose action had no active binding (per station per round)
  std::uint64_t not_focused = 0;     //!< rounds in which the session ran but was not focused
  std::uint64_t sessions_begun = 0;  //!< xrBeginSession calls that succeeded
  std::uint64_t session_losses = 0;  //!< STOPPING, LOSS_PENDING and EXITING, and calls that found the session lost
  std::uint64_t instance_losses = 0;
};

class OpenXrSource final : public PoseSource {
 public:
  //! Validates the configuration (throws as validate_openxr_config); loads nothing until start(), whose
  //! thread reports a missing runtime as status `failed`.
  explicit OpenXrSource(OpenXrConfig config);
  ~OpenXrSource() override;

  LengthUnit units() const override { return LengthUnit::m; }
  std::string name() const override;
  //! Every paint button but khr/simple's select click is read as a value (trigger, squeeze, the MX Ink's forces).
  bool has_force() const override { return config_.button != OpenXrButton::select; }
  OpenXrStats stats() const;
  const OpenXrConfig& config() const { return config_; }

 protected:
  void run(std::stop_token stop) override;

 private:
  struct Xr;  // the loader's handles and function pointers, alive only inside run()

  OpenXrConfig config_;
  struct AtomicStats {
    std::atomic<std::uint64_t> ticks{0}, tracking_lost{0}, inactive{0}, not_focused{0}, sessions_begun{0},
        session_losses{0}, instance_losses{0};
  };
  AtomicStats stats_;
};

}  // namespace scanpaint::tracking
