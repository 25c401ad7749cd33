#include "tracking/openxr_source.h"

#include <openxr/openxr.h>
#include <time.h>
#define XR_USE_TIMESPEC
#include <openxr/openxr_platform.h>
#include <openxr/openxr_reflection.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include "core/errors.h"

namespace scanpaint::tracking {
namespace openxr_detail {

constexpr const char* kMxInkExtension = "XR_LOGITECH_mx_ink_stylus_interaction";  // not in the 1.0.20 headers
constexpr const char* kViveTrackerExtension = XR_HTCX_VIVE_TRACKER_INTERACTION_EXTENSION_NAME;
constexpr const char* kSimpleProfile = "/interaction_profiles/khr/simple_controller";
constexpr const char* kIndexProfile = "/interaction_profiles/valve/index_controller";
constexpr const char* kTouchProfile = "/interaction_profiles/oculus/touch_controller";
constexpr const char* kViveTrackerProfile = "/interaction_profiles/htc/vive_tracker_htcx";
constexpr const char* kMxInkProfile = "/interaction_profiles/logitech/mx_ink_stylus_logitech";

constexpr std::array<std::string_view, 17> kTrackerRoles{
    "handheld_object", "left_foot", "right_foot", "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow",     "left_knee", "right_knee", "waist",         "chest",          "camera",
    "keyboard",        "left_wrist", "right_wrist", "left_ankle",  "right_ankle"};

// A zeroed OpenXR struct with its type set (brace-initializing only the type trips -Wmissing-field-initializers).
template <typename T>
T xr_struct(XrStructureType type) {
  T value{};
  value.type = type;
  return value;
}

// One failed call: what to tell the user.
struct XrFailure {
  std::string message;
};

std::string call_failed(const char* call, XrResult result) {
  return std::string(call) + " failed: " + openxr_result_name(result);
}

// A binding: the component path under the stylus's top-level path, and whether it is analog.
struct ButtonBinding {
  const char* component = nullptr;  // null: this profile has none for the button
  bool analog = false;
};

ButtonBinding button_binding(const char* profile, OpenXrButton button) {
  const std::string_view p = profile;
  if (p == kSimpleProfile) return {"input/select/click", false};
  if (p == kIndexProfile) {
    switch (button) {
      case OpenXrButton::trigger:
      case OpenXrButton::tip:
        return {"input/trigger/value", true};
      case OpenXrButton::squeeze:
        return {"input/squeeze/value", true};
      case OpenXrButton::select:
        return {"input/trigger/click", false};
    }
  }
  if (p == kTouchProfile) {
    if (button == OpenXrButton::squeeze) return {"input/squeeze/value", true};
    return {"input/trigger/value", true};
  }
  if (p == kViveTrackerProfile) {
    if (button == OpenXrButton::squeeze) return {"input/squeeze/click", false};
    return {"input/trigger/value", true};
  }
  if (p == kMxInkProfile) {
    switch (button) {
      case OpenXrButton::trigger:
        return {"input/cluster_middle_logitech/force", true};
      case OpenXrButton::squeeze:
        return {"input/cluster_front_logitech/click", false};
      case OpenXrButton::select:
      case OpenXrButton::tip:
        return {"input/tip_logitech/force", true};
    }
  }
  return {};
}

const char* pose_component(OpenXrPose pose) {
  switch (pose) {
    case OpenXrPose::aim:
      return "input/aim/pose";
    case OpenXrPose::grip:
      return "input/grip/pose";
    case OpenXrPose::tip:
      return "input/tip_logitech/pose";
  }
  return "input/aim/pose";
}

XrTime timespec_now(PFN_xrConvertTimespecTimeToTimeKHR convert, XrInstance instance, XrResult& result) {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  XrTime t = 0;
  result = convert(instance, &ts, &t);
  return t;
}

}  // namespace openxr_detail

bool is_vive_tracker_role(std::string_view role) {
  const auto& roles = openxr_detail::kTrackerRoles;
  return std::find(roles.begin(), roles.end(), role) != roles.end();
}

std::string openxr_result_name(std::int32_t result) {
  switch (result) {
#define SCANPAINT_XR_RESULT_NAME(name, value) \
  case value:                                 \
    return #name;
    XR_LIST_ENUM_XrResult(SCANPAINT_XR_RESULT_NAME)
#undef SCANPAINT_XR_RESULT_NAME
    default:
      return "XrResult(" + std::to_string(result) + ")";
  }
}

Eigen::Quaterniond openxr_device_from_sensor() {
  return Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()));
}

void validate_openxr_config(const OpenXrConfig& c) {
  if (c.stylus == OpenXrStylusDevice::vive_tracker && c.pose != OpenXrPose::grip)
    throw InvalidInput("openxr: a VIVE tracker has only a grip pose");
  if (c.pose == OpenXrPose::tip && c.stylus != OpenXrStylusDevice::mx_ink)
    throw InvalidInput("openxr: the tip pose is the MX Ink stylus's (stylus mx-ink)");
  if (c.button == OpenXrButton::tip && c.stylus != OpenXrStylusDevice::mx_ink)
    throw InvalidInput("openxr: the tip force button is the MX Ink stylus's (stylus mx-ink)");
  if (c.stylus == OpenXrStylusDevice::vive_tracker && !is_vive_tracker_role(c.stylus_tracker_role))
    throw InvalidInput("openxr: '" + c.stylus_tracker_role + "' is not a VIVE tracker role");
  if (c.object_tracker_role) {
    if (!is_vive_tracker_role(*c.object_tracker_role))
      throw InvalidInput("openxr: '" + *c.object_tracker_role + "' is not a VIVE tracker role");
    if (c.stylus == OpenXrStylusDevice::vive_tracker && *c.object_tracker_role == c.stylus_tracker_role)
      throw InvalidInput("openxr: the stylus and the object cannot be the same tracker role");
  }
  if (!std::isfinite(c.press_threshold) || !(c.press_threshold > 0) || c.press_threshold > 1)
    throw InvalidInput("openxr: the press threshold must be in (0, 1]");
  if (!std::isfinite(c.poll_rate_hz) || !(c.poll_rate_hz > 0) || c.poll_rate_hz > 2000)
    throw InvalidInput("openxr: the poll rate must be in (0, 2000] Hz");
  if (c.stylus_station < 1 || c.reference_station < 1 || c.stylus_station == c.reference_station)
    throw InvalidInput("openxr: the stylus and reference stations must be distinct and positive");
  if (c.retry_interval.count() <= 0) throw InvalidInput("openxr: the retry interval must be positive");
  if (c.queue_capacity == 0) throw InvalidInput("openxr: the queue capacity must be positive");
}

std::string openxr_stylus_user_path(const OpenXrConfig& c) {
  if (c.stylus == OpenXrStylusDevice::vive_tracker) return "/user/vive_tracker_htcx/role/" + c.stylus_tracker_role;
  return c.hand == OpenXrHand::left ? "/user/hand/left" : "/user/hand/right";
}

OpenXrSource::OpenXrSource(OpenXrConfig config) : PoseSource(config.queue_capacity), config_(std::move(config)) {
  validate_openxr_config(config_);
}

OpenXrSource::~OpenXrSource() { stop(); }

std::string OpenXrSource::name() const {
  std::string pose = config_.stylus == OpenXrStylusDevice::mx_ink ? "mx ink " : "";
  return "openxr " + pose + openxr_stylus_user_path(config_) + "/" + openxr_detail::pose_component(config_.pose);
}

OpenXrStats OpenXrSource::stats() const {
  OpenXrStats s;
  s.ticks = stats_.ticks.load();
  s.tracking_lost = stats_.tracking_lost.load();
  s.inactive = stats_.inactive.load();
  s.not_focused = stats_.not_focused.load();
  s.sessions_begun = stats_.sessions_begun.load();
  s.session_losses = stats_.session_losses.load();
  s.instance_losses = stats_.instance_losses.load();
  return s;
}

// Everything the thread holds of the loader: made and destroyed inside run(), in the order OpenXR requires
// (spaces and session before the instance; destroying the instance frees its action sets and actions).
struct OpenXrSource::Xr {
  XrInstance instance = XR_NULL_HANDLE;
  std::string runtime_name;
  bool mx_ink_enabled = false;
  bool vive_enabled = false;
  PFN_xrConvertTimespecTimeToTimeKHR convert_time = nullptr;
  XrActionSet action_set = XR_NULL_HANDLE;
  XrAction stylus_pose = XR_NULL_HANDLE, object_pose = XR_NULL_HANDLE, paint_value = XR_NULL_HANDLE,
           paint_click = XR_NULL_HANDLE;
  XrPath stylus_user = XR_NULL_PATH, object_user = XR_NULL_PATH;

  XrSession session = XR_NULL_HANDLE;
  XrSessionState state = XR_SESSION_STATE_UNKNOWN;
  bool running = false;
  XrSpace base = XR_NULL_HANDLE, stylus_space = XR_NULL_HANDLE, object_space = XR_NULL_HANDLE;

  void destroy_session() {
    if (session == XR_NULL_HANDLE) return;
    if (running) xrEndSession(session);  // may fail (lost, not stopping): destroying is what counts
    for (XrSpace* s : {&stylus_space, &object_space, &base}) {
      if (*s != XR_NULL_HANDLE) xrDestroySpace(*s);
      *s = XR_NULL_HANDLE;
    }
    xrDestroySession(session);
    session = XR_NULL_HANDLE;
    running = false;
    state = XR_SESSION_STATE_UNKNOWN;
  }
  void destroy_instance() {
    destroy_session();
    if (instance != XR_NULL_HANDLE) xrDestroyInstance(instance);
    instance = XR_NULL_HANDLE;
    action_set = XR_NULL_HANDLE;
    stylus_pose = object_pose = paint_value = paint_click = XR_NULL_HANDLE;
  }
  ~Xr() { destroy_instance(); }

  XrPath path(const std::string& text) {
    XrPath p = XR_NULL_PATH;
    const XrResult r = xrStringToPath(instance, text.c_str(), &p);
    if (XR_FAILED(r)) throw openxr_detail::XrFailure{openxr_detail::call_failed("xrStringToPath", r) + " for " + text};
    return p;
  }
};

namespace openxr_detail {

void check(XrResult r, const char* call) {
  if (XR_FAILED(r)) throw XrFailure{call_failed(call, r)};
}

void make_action(XrActionSet set, const char* name, const char* localized, XrActionType type,
                 XrPath subaction, XrAction& out) {
  XrActionCreateInfo info = xr_struct<XrActionCreateInfo>(XR_TYPE_ACTION_CREATE_INFO);
  std::snprintf(info.actionName, sizeof info.actionName, "%s", name);
  std::snprintf(info.localizedActionName, sizeof info.localizedActionName, "%s", localized);
  info.actionType = type;
  info.countSubactionPaths = 1;
  info.subactionPaths = &subaction;
  check(xrCreateAction(set, &info, &out), "xrCreateAction");
}

}  // namespace openxr_detail

void OpenXrSource::run(std::stop_token stop) {
  using namespace openxr_detail;
  const OpenXrConfig& c = config_;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / c.poll_rate_hz));
  Xr xr;
  bool ever_created = false;
  bool announced_running = false;

  // Makes the instance, its actions and bindings. Returns false with the status set (failed for a setup the
  // runtime cannot serve; disconnected when a runtime that worked before is not back yet).
  auto create_instance = [&]() -> bool {
    set_status(SourceStatus::connecting, "loading the OpenXR runtime");
    uint32_t count = 0;
    XrResult r = xrEnumerateInstanceExtensionProperties(nullptr, 0, &count, nullptr);
    std::vector<XrExtensionProperties> offered;
    if (XR_SUCCEEDED(r)) {
      offered.assign(count, xr_struct<XrExtensionProperties>(XR_TYPE_EXTENSION_PROPERTIES));
      r = xrEnumerateInstanceExtensionProperties(nullptr, count, &count, offered.data());
      offered.resize(count);
    }
    auto has = [&](const char* name) {
      return std::any_of(offered.begin(), offered.end(), [&](const auto& p) { return std::strcmp(p.extensionName, name) == 0; });
    };
    // The extensions this configuration needs are requested even when the listing lacks them: the instance
    // then fails with XR_ERROR_EXTENSION_NOT_PRESENT and the message says which one is missing. (Giving up
    // before xrCreateInstance would leave the 1.0.20 loader holding the runtime and its extension list, so
    // that a later attempt with another runtime manifest would still see the old list.) Without a runtime
    // the listing fails too (the loader loads the runtime to list its extensions).
    const bool listed = XR_SUCCEEDED(r);
    std::vector<const char*> enable{XR_MND_HEADLESS_EXTENSION_NAME, XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME};
    std::string missing;
    if (listed && !has(XR_MND_HEADLESS_EXTENSION_NAME))
      missing = "the OpenXR runtime does not offer XR_MND_headless: scanpaint reads poses only from headless sessions "
                "(a session bound to the painter's OpenGL context is not supported)";
    else if (listed && !has(XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME))
      missing = "the OpenXR runtime does not offer XR_KHR_convert_timespec_time, which a headless session needs for "
                "the time of its poses";
    const bool needs_vive = c.stylus == OpenXrStylusDevice::vive_tracker || c.object_tracker_role.has_value();
    const bool needs_mx_ink = c.stylus == OpenXrStylusDevice::mx_ink;
    xr.vive_enabled = needs_vive || has(kViveTrackerExtension);
    xr.mx_ink_enabled = needs_mx_ink || has(kMxInkExtension);
    if (listed && missing.empty() && needs_vive && !has(kViveTrackerExtension))
      missing = std::string("the OpenXR runtime does not offer ") + kViveTrackerExtension +
                ", needed for the VIVE tracker role(s) configured";
    if (listed && missing.empty() && needs_mx_ink && !has(kMxInkExtension))
      missing = std::string("the OpenXR runtime does not offer ") + kMxInkExtension + ", needed for the MX Ink stylus";
    if (xr.vive_enabled) enable.push_back(kViveTrackerExtension);
    if (xr.mx_ink_enabled) enable.push_back(kMxInkExtension);
    XrInstanceCreateInfo info = xr_struct<XrInstanceCreateInfo>(XR_TYPE_INSTANCE_CREATE_INFO);
    std::snprintf(info.applicationInfo.applicationName, sizeof info.applicationInfo.applicationName, "scanpaint");
    std::snprintf(info.applicationInfo.engineName, sizeof info.applicationInfo.engineName, "scanpaint");
    info.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
    info.enabledExtensionCount = static_cast<uint32_t>(enable.size());
    info.enabledExtensionNames = enable.data();
    r = xrCreateInstance(&info, &xr.instance);
    if (XR_FAILED(r)) {
      xr.instance = XR_NULL_HANDLE;
      std::string message = call_failed("xrCreateInstance", r);
      if (!missing.empty()) {
        set_status(SourceStatus::failed, message + ": " + missing);
        return false;
      }
      if (r == XR_ERROR_RUNTIME_UNAVAILABLE || r == XR_ERROR_RUNTIME_FAILURE || r == XR_ERROR_INSTANCE_LOST)
        message += ": no usable OpenXR runtime (the loader found none, or could not load it; XR_RUNTIME_JSON or "
                   "the active_runtime.json under ~/.config/openxr/1 or /etc/xdg/openxr/1 names it; "
                   "XR_LOADER_DEBUG=all says why)";
      if (ever_created) {
        set_status(SourceStatus::disconnected, message + "; retrying");
      } else {
        set_status(SourceStatus::failed, message);
      }
      return false;
    }
    if (!missing.empty()) {  // a runtime that accepted an extension it did not list
      xrDestroyInstance(xr.instance);
      xr.instance = XR_NULL_HANDLE;
      set_status(SourceStatus::failed, missing);
      return false;
    }
    ever_created = true;
    XrInstanceProperties props = xr_struct<XrInstanceProperties>(XR_TYPE_INSTANCE_PROPERTIES);
    xr.runtime_name = XR_SUCCEEDED(xrGetInstanceProperties(xr.instance, &props)) ? props.runtimeName : "OpenXR runtime";
    check(xrGetInstanceProcAddr(xr.instance, "xrConvertTimespecTimeToTimeKHR",
                                reinterpret_cast<PFN_xrVoidFunction*>(&xr.convert_time)),
          "xrGetInstanceProcAddr(xrConvertTimespecTimeToTimeKHR)");

    XrActionSetCreateInfo set_info = xr_struct<XrActionSetCreateInfo>(XR_TYPE_ACTION_SET_CREATE_INFO);
    std::snprintf(set_info.actionSetName, sizeof set_info.actionSetName, "scanpaint_stylus");
    std::snprintf(set_info.localizedActionSetName, sizeof set_info.localizedActionSetName, "scanpaint stylus");
    check(xrCreateActionSet(xr.instance, &set_info, &xr.action_set), "xrCreateActionSet");
    const std::string stylus_user = openxr_stylus_user_path(c);
    xr.stylus_user = xr.path(stylus_user);
    make_action(xr.action_set, "stylus_pose", "Stylus pose", XR_ACTION_TYPE_POSE_INPUT, xr.stylus_user, xr.stylus_pose);
    make_action(xr.action_set, "paint_value", "Paint (analog)", XR_ACTION_TYPE_FLOAT_INPUT, xr.stylus_user,
                xr.paint_value);
    make_action(xr.action_set, "paint_click", "Paint (button)", XR_ACTION_TYPE_BOOLEAN_INPUT, xr.stylus_user,
                xr.paint_click);
    std::string object_user;
    if (c.object_tracker_role) {
      object_user = "/user/vive_tracker_htcx/role/" + *c.object_tracker_role;
      xr.object_user = xr.path(object_user);
      make_action(xr.action_set, "object_pose", "Object tracker pose", XR_ACTION_TYPE_POSE_INPUT, xr.object_user,
                  xr.object_pose);
    }

    // One suggestion per profile, with every binding of that profile in it (a later call would replace it).
    auto suggest = [&](const char* profile, bool with_stylus) {
      std::vector<XrActionSuggestedBinding> bindings;
      if (with_stylus) {
        const char* pose = std::string_view(profile) == kViveTrackerProfile ? "input/grip/pose" : pose_component(c.pose);
        bindings.push_back({xr.stylus_pose, xr.path(stylus_user + "/" + pose)});
        const ButtonBinding button = button_binding(profile, c.button);
        if (button.component)
          bindings.push_back({button.analog ? xr.paint_value : xr.paint_click, xr.path(stylus_user + "/" + button.component)});
      }
      if (std::string_view(profile) == kViveTrackerProfile && c.object_tracker_role)
        bindings.push_back({xr.object_pose, xr.path(object_user + "/input/grip/pose")});
      XrInteractionProfileSuggestedBinding suggested = xr_struct<XrInteractionProfileSuggestedBinding>(XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
      suggested.interactionProfile = xr.path(profile);
      suggested.countSuggestedBindings = static_cast<uint32_t>(bindings.size());
      suggested.suggestedBindings = bindings.data();
      const XrResult result = xrSuggestInteractionProfileBindings(xr.instance, &suggested);
      if (XR_FAILED(result))
        throw XrFailure{call_failed("xrSuggestInteractionProfileBindings", result) + " for " + profile};
    };
    switch (c.stylus) {
      case OpenXrStylusDevice::controller:
        for (const char* p : {kSimpleProfile, kIndexProfile, kTouchProfile}) suggest(p, true);
        if (xr.mx_ink_enabled) suggest(kMxInkProfile, true);
        if (c.object_tracker_role) suggest(kViveTrackerProfile, false);
        break;
      case OpenXrStylusDevice::mx_ink:
        suggest(kMxInkProfile, true);
        if (c.object_tracker_role) suggest(kViveTrackerProfile, false);
        break;
      case OpenXrStylusDevice::vive_tracker:
        suggest(kViveTrackerProfile, true);
        break;
    }
    return true;
  };

  // Makes a session, attaches the actions and makes the spaces. Returns false (status set) when the system
  // is not available yet.
  auto create_session = [&]() -> bool {
    XrSystemGetInfo system_info = xr_struct<XrSystemGetInfo>(XR_TYPE_SYSTEM_GET_INFO);
    system_info.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
    XrSystemId system = XR_NULL_SYSTEM_ID;
    XrResult r = xrGetSystem(xr.instance, &system_info, &system);
    if (r == XR_ERROR_FORM_FACTOR_UNAVAILABLE) {
      set_status(SourceStatus::disconnected, "the OpenXR system is not available (XR_ERROR_FORM_FACTOR_UNAVAILABLE); retrying");
      return false;
    }
    check(r, "xrGetSystem");
    XrSessionCreateInfo session_info = xr_struct<XrSessionCreateInfo>(XR_TYPE_SESSION_CREATE_INFO);  // no graphics binding: XR_MND_headless
    session_info.systemId = system;
    r = xrCreateSession(xr.instance, &session_info, &xr.session);
    if (XR_FAILED(r)) {
      xr.session = XR_NULL_HANDLE;
      if (r == XR_ERROR_SYSTEM_INVALID) {
        set_status(SourceStatus::disconnected, call_failed("xrCreateSession", r) + "; retrying");
        return false;
      }
      throw XrFailure{call_failed("xrCreateSession", r)};
    }
    xr.state = XR_SESSION_STATE_UNKNOWN;
    XrSessionActionSetsAttachInfo attach = xr_struct<XrSessionActionSetsAttachInfo>(XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
    attach.countActionSets = 1;
    attach.actionSets = &xr.action_set;
    check(xrAttachSessionActionSets(xr.session, &attach), "xrAttachSessionActionSets");
    XrReferenceSpaceCreateInfo ref = xr_struct<XrReferenceSpaceCreateInfo>(XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
    ref.referenceSpaceType = c.space == OpenXrSpace::stage ? XR_REFERENCE_SPACE_TYPE_STAGE : XR_REFERENCE_SPACE_TYPE_LOCAL;
    ref.poseInReferenceSpace.orientation.w = 1;
    check(xrCreateReferenceSpace(xr.session, &ref, &xr.base), "xrCreateReferenceSpace");
    XrActionSpaceCreateInfo space = xr_struct<XrActionSpaceCreateInfo>(XR_TYPE_ACTION_SPACE_CREATE_INFO);
    space.action = xr.stylus_pose;
    space.subactionPath = xr.stylus_user;
    space.poseInActionSpace.orientation.w = 1;
    check(xrCreateActionSpace(xr.session, &space, &xr.stylus_space), "xrCreateActionSpace");
    if (xr.object_pose != XR_NULL_HANDLE) {
      space.action = xr.object_pose;
      space.subactionPath = xr.object_user;
      check(xrCreateActionSpace(xr.session, &space, &xr.object_space), "xrCreateActionSpace");
    }
    set_status(SourceStatus::connecting, "OpenXR session created on " + xr.runtime_name + ", waiting for READY");
    return true;
  };

  auto lose_session = [&](const std::string& why) {
    xr.destroy_session();
    stats_.session_losses.fetch_add(1);
    counters_.disconnects.fetch_add(1);
    announced_running = false;
    set_status(SourceStatus::disconnected, why + "; retrying");
  };
  auto lose_instance = [&](const std::string& why) {
    xr.destroy_instance();
    stats_.instance_losses.fetch_add(1);
    counters_.disconnects.fetch_add(1);
    announced_running = false;
    set_status(SourceStatus::disconnected, why + "; retrying");
  };

  // Handles the queued events. Returns false when the instance is gone.
  auto poll_events = [&]() -> bool {
    while (xr.instance != XR_NULL_HANDLE) {
      XrEventDataBuffer event = xr_struct<XrEventDataBuffer>(XR_TYPE_EVENT_DATA_BUFFER);
      const XrResult r = xrPollEvent(xr.instance, &event);
      if (r == XR_EVENT_UNAVAILABLE) return true;
      if (r == XR_ERROR_INSTANCE_LOST) {
        lose_instance(call_failed("xrPollEvent", r));
        return false;
      }
      check(r, "xrPollEvent");
      if (event.type == XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING) {
        lose_instance("the OpenXR instance is being lost (XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING)");
        return false;
      }
      if (event.type != XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED) continue;
      XrEventDataSessionStateChanged changed;
      std::memcpy(&changed, &event, sizeof changed);
      if (changed.session != xr.session || xr.session == XR_NULL_HANDLE) continue;
      xr.state = changed.state;
      switch (changed.state) {
        case XR_SESSION_STATE_READY: {
          XrSessionBeginInfo begin = xr_struct<XrSessionBeginInfo>(XR_TYPE_SESSION_BEGIN_INFO);
          begin.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_MONO;  // ignored when headless
          const XrResult b = xrBeginSession(xr.session, &begin);
          if (XR_FAILED(b)) {
            lose_session(call_failed("xrBeginSession", b));
            return true;
          }
          xr.running = true;
          stats_.sessions_begun.fetch_add(1);
          break;
        }
        case XR_SESSION_STATE_STOPPING: {
          const XrResult e = xrEndSession(xr.session);
          xr.running = false;
          stats_.session_losses.fetch_add(1);
          counters_.disconnects.fetch_add(1);
          announced_running = false;
          if (XR_FAILED(e)) {
            lose_session(call_failed("xrEndSession", e));
            return true;
          }
          set_status(SourceStatus::disconnected, "the OpenXR session is stopping (XR_SESSION_STATE_STOPPING); waiting for READY");
          break;
        }
        case XR_SESSION_STATE_LOSS_PENDING:
          lose_session("the OpenXR session is being lost (XR_SESSION_STATE_LOSS_PENDING)");
          return true;
        case XR_SESSION_STATE_EXITING:
          lose_session("the OpenXR runtime ended the session (XR_SESSION_STATE_EXITING)");
          return true;
        default:
          break;
      }
    }
    return true;
  };

  // A located pose as a sample; false (counted) when it is not usable.
  auto locate = [&](XrAction action, XrPath user, XrSpace space, XrTime time, PoseSample& s) -> bool {
    XrActionStateGetInfo get = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
    get.action = action;
    get.subactionPath = user;
    XrActionStatePose state = xr_struct<XrActionStatePose>(XR_TYPE_ACTION_STATE_POSE);
    check(xrGetActionStatePose(xr.session, &get, &state), "xrGetActionStatePose");
    if (!state.isActive) {
      stats_.inactive.fetch_add(1);
      return false;
    }
    XrSpaceLocation location = xr_struct<XrSpaceLocation>(XR_TYPE_SPACE_LOCATION);
    check(xrLocateSpace(space, xr.base, time, &location), "xrLocateSpace");
    constexpr XrSpaceLocationFlags valid = XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_POSITION_VALID_BIT;
    if ((location.locationFlags & valid) != valid) {
      stats_.tracking_lost.fetch_add(1);
      return false;
    }
    const XrPosef& p = location.pose;
    const Eigen::Quaterniond device(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
    const Eigen::Vector3d position(p.position.x, p.position.y, p.position.z);
    if (!position.allFinite() || !device.coeffs().allFinite() || !(device.norm() > 0.5)) {
      counters_.malformed.fetch_add(1);
      return false;
    }
    s.position = position;
    s.orientation = (device.normalized() * openxr_device_from_sensor()).normalized();
    return true;
  };

  auto read_inputs = [&](PoseSample& s) {
    XrActionStateGetInfo get = xr_struct<XrActionStateGetInfo>(XR_TYPE_ACTION_STATE_GET_INFO);
    get.subactionPath = xr.stylus_user;
    get.action = xr.paint_value;
    XrActionStateFloat value = xr_struct<XrActionStateFloat>(XR_TYPE_ACTION_STATE_FLOAT);
    check(xrGetActionStateFloat(xr.session, &get, &value), "xrGetActionStateFloat");
    get.action = xr.paint_click;
    XrActionStateBoolean click = xr_struct<XrActionStateBoolean>(XR_TYPE_ACTION_STATE_BOOLEAN);
    check(xrGetActionStateBoolean(xr.session, &get, &click), "xrGetActionStateBoolean");
    s.force = 0;
    s.pressed = false;
    if (value.isActive && std::isfinite(value.currentState)) {
      s.force = std::clamp(value.currentState, 0.0f, 1.0f);
      s.status |= pose_status::kForce;
      s.pressed = s.force >= c.press_threshold;
    }
    if (click.isActive && click.currentState) s.pressed = true;
  };

  // One round: sync, locate, publish. Returns false when the session was lost.
  auto read_round = [&]() {
    XrActiveActionSet active{xr.action_set, XR_NULL_PATH};
    XrActionsSyncInfo sync = xr_struct<XrActionsSyncInfo>(XR_TYPE_ACTIONS_SYNC_INFO);
    sync.countActiveActionSets = 1;
    sync.activeActionSets = &active;
    const XrResult r = xrSyncActions(xr.session, &sync);
    if (r == XR_ERROR_SESSION_LOST) {
      lose_session(call_failed("xrSyncActions", r));
      return;
    }
    check(r, "xrSyncActions");
    if (r == XR_SESSION_NOT_FOCUSED) {
      stats_.not_focused.fetch_add(1);
      return;
    }
    // The poses are located at the runtime's time for the host's now (CLOCK_MONOTONIC, converted by the
    // runtime); t_s is that moment, `received` the moment the poses and inputs were in hand.
    XrResult tr = XR_SUCCESS;
    const auto measured = std::chrono::steady_clock::now();
    const XrTime time = timespec_now(xr.convert_time, xr.instance, tr);
    check(tr, "xrConvertTimespecTimeToTimeKHR");
    stats_.ticks.fetch_add(1);
    if (!announced_running) {
      announced_running = true;
      if (stats_.sessions_begun.load() > 1 || stats_.instance_losses.load() > 0) counters_.reconnects.fetch_add(1);
      set_status(SourceStatus::running, "reading " + name() + " from " + xr.runtime_name);
    }
    const double t_s = seconds_since_start(measured);
    if (xr.object_space != XR_NULL_HANDLE) {
      PoseSample object;
      object.station = c.reference_station;
      object.t_s = t_s;
      if (locate(xr.object_pose, xr.object_user, xr.object_space, time, object)) {
        object.received = std::chrono::steady_clock::now();
        publish(object);
      }
    }
    PoseSample stylus;
    stylus.station = c.stylus_station;
    stylus.t_s = t_s;
    if (locate(xr.stylus_pose, xr.stylus_user, xr.stylus_space, time, stylus)) {
      read_inputs(stylus);
      stylus.received = std::chrono::steady_clock::now();
      publish(stylus);
    }
  };

  auto next = std::chrono::steady_clock::now();
  while (!stop.stop_requested()) {
    try {
      if (xr.instance == XR_NULL_HANDLE && !create_instance()) {
        if (status() == SourceStatus::failed) {
          xr.destroy_instance();
          return;
        }
        if (!sleep_for(stop, c.retry_interval)) break;
        continue;
      }
      if (xr.session == XR_NULL_HANDLE && !create_session()) {
        if (!sleep_for(stop, c.retry_interval)) break;
        continue;
      }
      if (!poll_events()) {
        if (!sleep_for(stop, c.retry_interval)) break;
        continue;
      }
      if (xr.session == XR_NULL_HANDLE) {  // lost while handling the events
        if (!sleep_for(stop, c.retry_interval)) break;
        continue;
      }
      if (xr.running) read_round();
    } catch (const XrFailure& failure) {
      // A call the runtime refused outside the losses handled above: a setup it cannot serve.
      xr.destroy_instance();
      set_status(SourceStatus::failed, failure.message);
      return;
    }
    next += period;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // fell behind: no burst to catch up
    if (!sleep_for(stop, next - now)) break;
  }
  xr.destroy_instance();
}

}  // namespace scanpaint::tracking
