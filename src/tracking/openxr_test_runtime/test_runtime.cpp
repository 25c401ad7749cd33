// scanpaint's test OpenXR runtime: a shared library that the Khronos loader loads through a runtime manifest
// (XR_RUNTIME_JSON), so that OpenXrSource can be run through the real loader without a headset. It plays a
// motion file (openxr_motion.h describes the format; the manifest's "runtime" object names it under the key
// "scanpaint_motion", relative to the manifest's directory, or the environment variable
// SCANPAINT_OPENXR_MOTION names it).
//
//  [X] Loader negotiation (interface version 1) and xrGetInstanceProcAddr; only
//      xrNegotiateLoaderRuntimeInterface is exported.
//  [X] Extensions: XR_MND_headless, XR_KHR_convert_timespec_time, XR_HTCX_vive_tracker_interaction,
//      XR_LOGITECH_mx_ink_stylus_interaction (the motion file may offer fewer).
//  [X] Headless sessions only (a graphics binding is refused): IDLE → READY at creation; xrBeginSession →
//      SYNCHRONIZED → VISIBLE → FOCUSED. The motion's script clock starts at the instance's first
//      xrBeginSession.
//  [X] Actions: pose, float and boolean; suggested bindings checked against the spec's paths for
//      khr/simple_controller, valve/index_controller, oculus/touch_controller, htc/vive_tracker_htcx and
//      logitech/mx_ink_stylus_logitech (XR_ERROR_PATH_UNSUPPORTED otherwise, or when the profile's extension
//      is not enabled). Each top-level path of the motion has one active profile; an action's state comes
//      from the first of its suggested bindings for that profile that the motion plays.
//  [X] Poses, values and location flags hold from one frame of the motion to the next (no interpolation).
//  [X] Faults from the motion file: STOPPING (READY again after a pause), EXITING, LOSS_PENDING (the system
//      unavailable for a while), at script times.
//  [X] A clock of its own: XrTime counts from the runtime's epoch (1e18 ns at the moment the library was
//      loaded), never a CLOCK_MONOTONIC reading; XR_KHR_convert_timespec_time converts both ways, and
//      xrLocateSpace answers a time more than 10 s from the runtime's now (a clock mix-up) with no VALID bit.
//  [X] $SCANPAINT_OPENXR_LOCATE_LOG names a file that gets, when the instance is destroyed, one line per
//      xrLocateSpace of an action space: "ACTION XRTIME MONOTONIC_NS ANSWERED_NS FLAGS X Y Z" (the time asked
//      for, the CLOCK_MONOTONIC moment it stands for, when the runtime answered, the result), so that a
//      benchmark can measure a sample's age against the runtime's own account.
//  [ ] Frames (xrWaitFrame...), swapchains, views, haptics, xrEnumerateBoundSourcesForAction: not provided.
//
// It does not link scanpaint's libraries: it is a stand-alone player of a text file, so that what it plays
// is exactly what a test or `scanpaint emulate openxr-runtime` wrote.

#include <openxr/openxr.h>
#include <time.h>
#define XR_USE_TIMESPEC
#include <openxr/openxr_platform.h>
#include <openxr/openxr_reflection.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

// The loader's negotiation structs: not in the 1.0.20 headers (openxr_loader_negotiation.h came with 1.0.33);
// declared here from the loader's interface, field for field.
extern "C" {
enum XrLoaderInterfaceStructs {
  XR_LOADER_INTERFACE_STRUCT_UNINTIALIZED = 0,
  XR_LOADER_INTERFACE_STRUCT_LOADER_INFO = 1,
  XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST = 2,
  XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST = 3,
};
struct XrNegotiateLoaderInfo {
  XrLoaderInterfaceStructs structType;
  uint32_t structVersion;
  size_t structSize;
  uint32_t minInterfaceVersion;
  uint32_t maxInterfaceVersion;
  XrVersion minApiVersion;
  XrVersion maxApiVersion;
};
struct XrNegotiateRuntimeRequest {
  XrLoaderInterfaceStructs structType;
  uint32_t structVersion;
  size_t structSize;
  uint32_t runtimeInterfaceVersion;
  XrVersion runtimeApiVersion;
  PFN_xrGetInstanceProcAddr getInstanceProcAddr;
};
__attribute__((visibility("default"))) XrResult xrNegotiateLoaderRuntimeInterface(const XrNegotiateLoaderInfo* loaderInfo,
                                                                                  XrNegotiateRuntimeRequest* runtimeRequest);
}
static_assert(sizeof(XrNegotiateLoaderInfo) == 40 && sizeof(XrNegotiateRuntimeRequest) == 40);

namespace scanpaint_test_runtime {

constexpr uint32_t kLoaderInfoStructVersion = 1;
constexpr uint32_t kRuntimeInfoStructVersion = 1;
constexpr uint32_t kLoaderRuntimeInterfaceVersion = 1;
constexpr const char* kMxInkExtension = "XR_LOGITECH_mx_ink_stylus_interaction";
constexpr const char* kViveTrackerExtension = "XR_HTCX_vive_tracker_interaction";

void log(const std::string& message) { std::fprintf(stderr, "scanpaint test runtime: %s\n", message.c_str()); }

// ---- the motion file ----

struct PoseKey {
  XrSpaceLocationFlags flags = 0;
  XrPosef pose{{0, 0, 0, 1}, {0, 0, 0}};
};
enum class FaultKind { stopping, exiting, loss_pending };
struct Fault {
  double at_s = 0;
  FaultKind kind = FaultKind::stopping;
  double recover_s = 0.2;
};
struct Motion {
  bool extensions_given = false;
  std::vector<std::string> extensions;
  std::map<std::string, std::string> profiles;  // top-level user path → active interaction profile
  std::vector<Fault> faults;
  std::map<std::string, std::vector<std::pair<double, PoseKey>>> poses;
  std::map<std::string, std::vector<std::pair<double, float>>> values;
};

// Reads the motion file; on failure returns false with the reason in `error`.
bool parse_motion(std::istream& in, const std::string& name, Motion& motion, std::string& error) {
  std::string line;
  std::size_t line_number = 0;
  double frame_t = 0;
  bool header = false;
  auto fail = [&](const std::string& why) {
    error = name + ":" + std::to_string(line_number) + ": " + why;
    return false;
  };
  while (std::getline(in, line)) {
    ++line_number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::string word;
    if (!(fields >> word)) continue;
    if (!header) {
      int version = 0;
      if (word != "scanpaint-openxr-motion" || !(fields >> version) || version != 1)
        return fail("expected the header 'scanpaint-openxr-motion 1'");
      header = true;
      continue;
    }
    if (word == "extensions") {
      motion.extensions_given = true;
      std::string e;
      while (fields >> e) motion.extensions.push_back(e);
    } else if (word == "profile") {
      std::string user, profile;
      if (!(fields >> user >> profile)) return fail("profile takes USER_PATH PROFILE_PATH");
      motion.profiles[user] = profile;
    } else if (word == "fault") {
      Fault f;
      std::string kind;
      if (!(fields >> f.at_s >> kind)) return fail("fault takes TIME KIND [RECOVER_S]");
      if (kind == "stopping") f.kind = FaultKind::stopping;
      else if (kind == "exiting") f.kind = FaultKind::exiting;
      else if (kind == "loss_pending") f.kind = FaultKind::loss_pending;
      else return fail("unknown fault '" + kind + "'");
      double recover = 0;
      if (fields >> recover) f.recover_s = recover;
      motion.faults.push_back(f);
    } else if (word == "frame") {
      if (!(fields >> frame_t) || !std::isfinite(frame_t)) return fail("frame takes a time in seconds");
    } else if (word == "pose") {
      std::string path;
      PoseKey k;
      unsigned long long flags = 0;
      if (!(fields >> path >> flags >> k.pose.position.x >> k.pose.position.y >> k.pose.position.z >> k.pose.orientation.x >>
            k.pose.orientation.y >> k.pose.orientation.z >> k.pose.orientation.w))
        return fail("pose takes PATH FLAGS PX PY PZ QX QY QZ QW");
      k.flags = static_cast<XrSpaceLocationFlags>(flags);
      motion.poses[path].emplace_back(frame_t, k);
    } else if (word == "value") {
      std::string path;
      float v = 0;
      if (!(fields >> path >> v)) return fail("value takes PATH VALUE");
      motion.values[path].emplace_back(frame_t, v);
    } else {
      return fail("unknown line '" + word + "'");
    }
  }
  if (!header) return fail("empty file (expected the header 'scanpaint-openxr-motion 1')");
  return true;
}

// The newest key at or before t (the first key before the motion starts); null when there are none.
template <typename T>
const T* key_at(const std::vector<std::pair<double, T>>& keys, double t) {
  if (keys.empty()) return nullptr;
  auto it = std::upper_bound(keys.begin(), keys.end(), t, [](double v, const std::pair<double, T>& k) { return v < k.first; });
  if (it == keys.begin()) return &keys.front().second;
  return &std::prev(it)->second;
}

// Finds and reads the motion: $SCANPAINT_OPENXR_MOTION, else the manifest's runtime.scanpaint_motion.
// No motion at all is an empty world (no device plays).
bool load_motion(Motion& motion, std::string& error) {
  std::filesystem::path path;
  if (const char* direct = std::getenv("SCANPAINT_OPENXR_MOTION"); direct && *direct) {
    path = direct;
  } else if (const char* manifest = std::getenv("XR_RUNTIME_JSON"); manifest && *manifest) {
    std::ifstream in(manifest);
    if (!in) return true;
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("runtime") || !j["runtime"].is_object()) return true;
    const auto& rt = j["runtime"];
    if (!rt.contains("scanpaint_motion") || !rt["scanpaint_motion"].is_string()) return true;
    path = rt["scanpaint_motion"].get<std::string>();
    if (path.is_relative()) path = std::filesystem::path(manifest).parent_path() / path;
  } else {
    return true;
  }
  std::ifstream in(path);
  if (!in) {
    error = "cannot read the motion file " + path.string();
    return false;
  }
  return parse_motion(in, path.string(), motion, error);
}

// ---- interaction profiles (the spec's tables) ----

struct ProfileSpec {
  const char* profile;
  const char* extension;  // null: core
  std::vector<std::string> users;
  std::vector<std::string> components;                           // every user path
  std::map<std::string, std::vector<std::string>> user_specific;  // a user path → its own components
};

const std::vector<ProfileSpec>& profile_specs() {
  static const std::vector<ProfileSpec> specs = [] {
    const std::vector<std::string> hands{"/user/hand/left", "/user/hand/right"};
    std::vector<std::string> roles;
    for (const char* r : {"handheld_object", "left_foot", "right_foot", "left_shoulder", "right_shoulder", "left_elbow",
                          "right_elbow", "left_knee", "right_knee", "waist", "chest", "camera", "keyboard"})
      roles.push_back(std::string("/user/vive_tracker_htcx/role/") + r);
    std::vector<ProfileSpec> s;
    s.push_back({"/interaction_profiles/khr/simple_controller", nullptr, hands,
                 {"input/select/click", "input/menu/click", "input/grip/pose", "input/aim/pose", "output/haptic"}, {}});
    s.push_back({"/interaction_profiles/valve/index_controller", nullptr, hands,
                 {"input/system/click", "input/system/touch", "input/a/click", "input/a/touch", "input/b/click",
                  "input/b/touch", "input/squeeze/value", "input/squeeze/force", "input/trigger/click",
                  "input/trigger/value", "input/trigger/touch", "input/thumbstick/x", "input/thumbstick/y",
                  "input/thumbstick/click", "input/thumbstick/touch", "input/trackpad/x", "input/trackpad/y",
                  "input/trackpad/force", "input/trackpad/touch", "input/grip/pose", "input/aim/pose", "output/haptic"},
                 {}});
    s.push_back({"/interaction_profiles/oculus/touch_controller", nullptr, hands,
                 {"input/squeeze/value", "input/trigger/value", "input/trigger/touch", "input/thumbstick/x",
                  "input/thumbstick/y", "input/thumbstick/click", "input/thumbstick/touch", "input/thumbrest/touch",
                  "input/grip/pose", "input/aim/pose", "output/haptic"},
                 {{"/user/hand/left",
                   {"input/x/click", "input/x/touch", "input/y/click", "input/y/touch", "input/menu/click"}},
                  {"/user/hand/right",
                   {"input/a/click", "input/a/touch", "input/b/click", "input/b/touch", "input/system/click"}}}});
    s.push_back({"/interaction_profiles/htc/vive_tracker_htcx", kViveTrackerExtension, roles,
                 {"input/system/click", "input/menu/click", "input/trigger/click", "input/squeeze/click",
                  "input/trigger/value", "input/trackpad/x", "input/trackpad/y", "input/trackpad/click",
                  "input/trackpad/touch", "input/grip/pose", "output/haptic"},
                 {}});
    s.push_back({"/interaction_profiles/logitech/mx_ink_stylus_logitech", kMxInkExtension, hands,
                 {"input/tip_logitech/force", "input/cluster_middle_logitech/force", "input/cluster_front_logitech/click",
                  "input/cluster_front_logitech/double_tap_logitech", "input/cluster_back_logitech/click",
                  "input/cluster_back_logitech/double_tap_logitech", "input/system/click",
                  "input/dock_logitech/docked_logitech", "input/grip/pose", "input/aim/pose", "input/tip_logitech/pose",
                  "output/haptic"},
                 {}});
    return s;
  }();
  return specs;
}

// Whether binding is one of the profile's paths (a top-level path, then one of its components).
bool binding_allowed(const ProfileSpec& spec, const std::string& binding) {
  for (const std::string& user : spec.users) {
    if (binding.size() <= user.size() + 1 || binding.compare(0, user.size(), user) != 0 || binding[user.size()] != '/')
      continue;
    const std::string component = binding.substr(user.size() + 1);
    if (std::find(spec.components.begin(), spec.components.end(), component) != spec.components.end()) return true;
    auto own = spec.user_specific.find(user);
    if (own != spec.user_specific.end() && std::find(own->second.begin(), own->second.end(), component) != own->second.end())
      return true;
  }
  return false;
}

// ---- handles ----

struct Instance;
struct Session;

struct ActionSet {
  Instance* instance = nullptr;
  std::string name;
};
struct Action {
  ActionSet* set = nullptr;
  std::string name;
  XrActionType type = XR_ACTION_TYPE_BOOLEAN_INPUT;
  std::vector<XrPath> subactions;
};
struct Space {
  Session* session = nullptr;
  Action* action = nullptr;  // null: a reference space
  XrPath subaction = XR_NULL_PATH;
  XrPosef offset{{0, 0, 0, 1}, {0, 0, 0}};
};
struct Session {
  Instance* instance = nullptr;
  XrSessionState state = XR_SESSION_STATE_IDLE;
  bool running = false;
  bool lost = false;
  bool attached = false;
  std::set<ActionSet*> attached_sets;
  bool synced = false;
  XrTime sync_time = 0;
  FaultKind after_end = FaultKind::stopping;
  bool pending_end_fault = false;
  double recover_s = 0;
  XrTime ready_at = 0;  // 0: no READY pending
};
struct Instance {
  Motion motion;
  std::set<std::string> enabled;
  std::vector<std::string> paths;  // XrPath n names paths[n - 1]
  std::map<std::string, XrPath> path_ids;
  std::map<std::string, std::vector<std::pair<Action*, std::string>>> bindings;  // profile → (action, binding)
  bool any_attached = false;
  XrTime anchor = 0;  // the script clock's zero: the first xrBeginSession
  std::string locate_log_path;  // $SCANPAINT_OPENXR_LOCATE_LOG at xrCreateInstance; empty: no log
  std::string locate_log;       // written to locate_log_path by xrDestroyInstance
  std::vector<bool> fired;
  XrTime system_unavailable_until = 0;
  std::deque<XrEventDataBuffer> events;
  std::set<Session*> sessions;
  std::set<ActionSet*> sets;
  std::set<Action*> actions;
  std::set<Space*> spaces;
};

std::mutex g_mutex;
std::set<Instance*> g_instances;

template <typename H, typename T>
H to_handle(T* p) {
  return reinterpret_cast<H>(p);
}
template <typename T, typename H>
T* from_handle(H h) {
  return reinterpret_cast<T*>(h);
}

Instance* instance_of(XrInstance h) {
  auto* p = from_handle<Instance>(h);
  return g_instances.count(p) ? p : nullptr;
}
Session* session_of(XrSession h) {
  auto* p = from_handle<Session>(h);
  for (Instance* i : g_instances)
    if (i->sessions.count(p)) return p;
  return nullptr;
}
ActionSet* set_of(XrActionSet h) {
  auto* p = from_handle<ActionSet>(h);
  for (Instance* i : g_instances)
    if (i->sets.count(p)) return p;
  return nullptr;
}
Action* action_of(XrAction h) {
  auto* p = from_handle<Action>(h);
  for (Instance* i : g_instances)
    if (i->actions.count(p)) return p;
  return nullptr;
}
Space* space_of(XrSpace h) {
  auto* p = from_handle<Space>(h);
  for (Instance* i : g_instances)
    if (i->spaces.count(p)) return p;
  return nullptr;
}

// The runtime's clock. As on real runtimes, XrTime has an epoch of the runtime's own: 1e18 ns (31.7 years)
// at the moment the library was loaded, so that no CLOCK_MONOTONIC reading (the time since boot) is a
// plausible XrTime. A reader gets XrTimes from xrConvertTimespecTimeToTimeKHR and maps them back with
// xrConvertTimeToTimespecTimeKHR; one that passed a monotonic reading as it is would ask for a moment decades
// away, and xrLocateSpace would answer it with no VALID bit.
constexpr XrTime kClockAtLoad = 1000000000000000000;
// A pose more than this far from the runtime's now is not one it knows.
constexpr XrTime kKnownTimeWindow = 10 * XrTime{1000000000};
XrTime monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<XrTime>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}
const XrTime g_monotonic_at_load = monotonic_ns();
XrTime xr_time_of_monotonic(XrTime monotonic) { return monotonic - g_monotonic_at_load + kClockAtLoad; }
XrTime monotonic_of_xr_time(XrTime time) { return time - kClockAtLoad + g_monotonic_at_load; }
XrTime now_ns() { return xr_time_of_monotonic(monotonic_ns()); }
double script_s(const Instance& inst, XrTime t) { return inst.anchor ? static_cast<double>(t - inst.anchor) * 1e-9 : 0.0; }

const std::string* path_string(const Instance& inst, XrPath p) {
  if (p == XR_NULL_PATH || p > inst.paths.size()) return nullptr;
  return &inst.paths[p - 1];
}

void queue_state(Session& s, XrSessionState state, XrTime t) {
  s.state = state;
  XrEventDataBuffer buffer{};
  XrEventDataSessionStateChanged e{XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED, nullptr, to_handle<XrSession>(&s), state, t};
  static_assert(sizeof e <= sizeof buffer);
  std::memcpy(&buffer, &e, sizeof e);
  s.instance->events.push_back(buffer);
}

// Fires the motion's faults that are due and the READY states that are pending.
void advance(Instance& inst) {
  const XrTime now = now_ns();
  for (Session* s : inst.sessions) {
    if (s->ready_at && now >= s->ready_at && s->state == XR_SESSION_STATE_IDLE && !s->lost) {
      s->ready_at = 0;
      queue_state(*s, XR_SESSION_STATE_READY, now);
    }
  }
  if (!inst.anchor) return;
  const double t = script_s(inst, now);
  for (std::size_t i = 0; i < inst.motion.faults.size(); ++i) {
    const Fault& f = inst.motion.faults[i];
    if (inst.fired[i] || t < f.at_s) continue;
    Session* target = nullptr;
    for (Session* s : inst.sessions)
      if (s->running && s->state == XR_SESSION_STATE_FOCUSED) target = s;
    if (!target) continue;  // waits for a running session
    inst.fired[i] = true;
    if (f.kind == FaultKind::loss_pending) {
      queue_state(*target, XR_SESSION_STATE_LOSS_PENDING, now);
      target->lost = true;
      inst.system_unavailable_until = now + static_cast<XrTime>(f.recover_s * 1e9);
    } else {
      queue_state(*target, XR_SESSION_STATE_VISIBLE, now);
      queue_state(*target, XR_SESSION_STATE_SYNCHRONIZED, now);
      queue_state(*target, XR_SESSION_STATE_STOPPING, now);
      target->pending_end_fault = true;
      target->after_end = f.kind;
      target->recover_s = f.recover_s;
    }
  }
}

template <typename T>
XrResult copy_out(const std::vector<T>& items, uint32_t capacity, uint32_t* count, T* out) {
  if (!count) return XR_ERROR_VALIDATION_FAILURE;
  *count = static_cast<uint32_t>(items.size());
  if (capacity == 0) return XR_SUCCESS;
  if (capacity < items.size()) return XR_ERROR_SIZE_INSUFFICIENT;
  for (std::size_t i = 0; i < items.size(); ++i) out[i] = items[i];
  return XR_SUCCESS;
}

// ---- the binding an action's state comes from ----

// The binding path (a motion path) of `action` for the top-level path `sub` (or any of its subaction paths),
// through the active profile's suggested bindings; empty when none plays.
std::string resolve(const Session& s, const Action& a, XrPath sub) {
  const Instance& inst = *s.instance;
  if (!s.attached_sets.count(a.set)) return {};
  std::vector<XrPath> users;
  if (sub != XR_NULL_PATH) users.push_back(sub);
  else users = a.subactions;
  std::vector<std::string> user_names;
  for (XrPath p : users)
    if (auto* n = path_string(inst, p)) user_names.push_back(*n);
  if (users.empty())
    for (const auto& [user, profile] : inst.motion.profiles) user_names.push_back(user);
  for (const std::string& user : user_names) {
    auto profile = inst.motion.profiles.find(user);
    if (profile == inst.motion.profiles.end()) continue;
    auto suggested = inst.bindings.find(profile->second);
    if (suggested == inst.bindings.end()) continue;
    for (const auto& [bound, binding] : suggested->second) {
      if (bound != &a || binding.compare(0, user.size() + 1, user + "/") != 0) continue;
      if (inst.motion.poses.count(binding) || inst.motion.values.count(binding)) return binding;
    }
  }
  return {};
}

bool valid_subaction(const Action& a, XrPath sub) {
  return sub == XR_NULL_PATH || std::find(a.subactions.begin(), a.subactions.end(), sub) != a.subactions.end();
}

// ---- pose math ----

XrQuaternionf mul(const XrQuaternionf& a, const XrQuaternionf& b) {
  return {a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}
XrVector3f rotate(const XrQuaternionf& q, const XrVector3f& v) {
  const XrQuaternionf p{v.x, v.y, v.z, 0};
  const XrQuaternionf c{-q.x, -q.y, -q.z, q.w};
  const XrQuaternionf r = mul(mul(q, p), c);
  return {r.x, r.y, r.z};
}
XrPosef compose(const XrPosef& a, const XrPosef& b) {  // a ∘ b
  const XrVector3f p = rotate(a.orientation, b.position);
  return {mul(a.orientation, b.orientation), {a.position.x + p.x, a.position.y + p.y, a.position.z + p.z}};
}
XrPosef inverse(const XrPosef& a) {
  const XrQuaternionf c{-a.orientation.x, -a.orientation.y, -a.orientation.z, a.orientation.w};
  const XrVector3f p = rotate(c, a.position);
  return {c, {-p.x, -p.y, -p.z}};
}

constexpr XrSpaceLocationFlags kAllFlags = XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_POSITION_VALID_BIT |
                                           XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT |
                                           XR_SPACE_LOCATION_POSITION_TRACKED_BIT;

// The space's pose in the world (reference spaces are the world itself) at time t.
PoseKey locate(const Space& sp, XrTime t) {
  if (!sp.action) return {kAllFlags, sp.offset};
  const Session& s = *sp.session;
  if (!s.running || !s.synced || s.lost) return {};
  const std::string binding = resolve(s, *sp.action, sp.subaction);
  if (binding.empty()) return {};
  auto keys = s.instance->motion.poses.find(binding);
  if (keys == s.instance->motion.poses.end()) return {};
  const PoseKey* k = key_at(keys->second, script_s(*s.instance, t));
  if (!k) return {};
  return {k->flags, compose(k->pose, sp.offset)};
}

// ---- the entry points ----

const std::vector<XrExtensionProperties>& known_extensions() {
  static const std::vector<XrExtensionProperties> known = [] {
    std::vector<XrExtensionProperties> v;
    auto add = [&v](const char* name, uint32_t version) {
      XrExtensionProperties p{XR_TYPE_EXTENSION_PROPERTIES, nullptr, {}, version};
      std::snprintf(p.extensionName, sizeof p.extensionName, "%s", name);
      v.push_back(p);
    };
    add(XR_MND_HEADLESS_EXTENSION_NAME, 2);
    add(XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME, 1);
    add(kViveTrackerExtension, 1);
    add(kMxInkExtension, 1);
    return v;
  }();
  return known;
}

std::vector<XrExtensionProperties> offered_extensions(const Motion& motion) {
  if (!motion.extensions_given) return known_extensions();
  std::vector<XrExtensionProperties> out;
  for (const auto& p : known_extensions())
    if (std::find(motion.extensions.begin(), motion.extensions.end(), p.extensionName) != motion.extensions.end())
      out.push_back(p);
  return out;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateInstanceExtensionProperties(const char* layerName, uint32_t capacity,
                                                                      uint32_t* count, XrExtensionProperties* props) {
  if (layerName && *layerName) return XR_ERROR_API_LAYER_NOT_PRESENT;
  Motion motion;
  std::string error;
  if (!load_motion(motion, error)) {
    log(error);
    return XR_ERROR_RUNTIME_FAILURE;
  }
  return copy_out(offered_extensions(motion), capacity, count, props);
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateApiLayerProperties(uint32_t, uint32_t* count, XrApiLayerProperties*) {
  if (!count) return XR_ERROR_VALIDATION_FAILURE;
  *count = 0;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateInstance(const XrInstanceCreateInfo* info, XrInstance* out) {
  if (!info || !out || info->type != XR_TYPE_INSTANCE_CREATE_INFO) return XR_ERROR_VALIDATION_FAILURE;
  if (XR_VERSION_MAJOR(info->applicationInfo.apiVersion) != 1) return XR_ERROR_API_VERSION_UNSUPPORTED;
  auto inst = std::make_unique<Instance>();
  std::string error;
  if (!load_motion(inst->motion, error)) {
    log(error);
    return XR_ERROR_RUNTIME_FAILURE;
  }
  const auto offered = offered_extensions(inst->motion);
  for (uint32_t i = 0; i < info->enabledExtensionCount; ++i) {
    const std::string name = info->enabledExtensionNames[i];
    const bool known = std::any_of(offered.begin(), offered.end(), [&](const auto& p) { return name == p.extensionName; });
    if (!known) return XR_ERROR_EXTENSION_NOT_PRESENT;
    inst->enabled.insert(name);
  }
  inst->fired.assign(inst->motion.faults.size(), false);
  if (const char* log_path = std::getenv("SCANPAINT_OPENXR_LOCATE_LOG"); log_path && *log_path) inst->locate_log_path = log_path;
  std::lock_guard lock(g_mutex);
  *out = to_handle<XrInstance>(inst.get());
  g_instances.insert(inst.release());
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroyInstance(XrInstance h) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  for (Space* p : inst->spaces) delete p;
  for (Action* p : inst->actions) delete p;
  for (ActionSet* p : inst->sets) delete p;
  for (Session* p : inst->sessions) delete p;
  if (!inst->locate_log_path.empty()) {
    if (std::FILE* f = std::fopen(inst->locate_log_path.c_str(), "a")) {
      std::fwrite(inst->locate_log.data(), 1, inst->locate_log.size(), f);
      std::fclose(f);
    }
  }
  g_instances.erase(inst);
  delete inst;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetInstanceProperties(XrInstance h, XrInstanceProperties* props) {
  std::lock_guard lock(g_mutex);
  if (!instance_of(h)) return XR_ERROR_HANDLE_INVALID;
  if (!props) return XR_ERROR_VALIDATION_FAILURE;
  props->runtimeVersion = XR_MAKE_VERSION(0, 1, 0);
  std::snprintf(props->runtimeName, sizeof props->runtimeName, "scanpaint test runtime");
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtResultToString(XrInstance, XrResult value, char buffer[XR_MAX_RESULT_STRING_SIZE]) {
  const char* name = nullptr;
  switch (static_cast<int>(value)) {
#define SCANPAINT_RT_RESULT(n, v) \
  case n:                         \
    name = #n;                    \
    break;
    XR_LIST_ENUM_XrResult(SCANPAINT_RT_RESULT)
#undef SCANPAINT_RT_RESULT
    default:
      break;
  }
  if (name) std::snprintf(buffer, XR_MAX_RESULT_STRING_SIZE, "%s", name);
  else std::snprintf(buffer, XR_MAX_RESULT_STRING_SIZE, "XR_UNKNOWN_%d", static_cast<int>(value));
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtStructureTypeToString(XrInstance, XrStructureType value,
                                                       char buffer[XR_MAX_STRUCTURE_NAME_SIZE]) {
  std::snprintf(buffer, XR_MAX_STRUCTURE_NAME_SIZE, "XR_STRUCTURE_TYPE_%d", static_cast<int>(value));
  return XR_SUCCESS;
}

constexpr XrSystemId kSystemId = 1;

XRAPI_ATTR XrResult XRAPI_CALL rtGetSystem(XrInstance h, const XrSystemGetInfo* info, XrSystemId* id) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!info || !id) return XR_ERROR_VALIDATION_FAILURE;
  if (info->formFactor != XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY) return XR_ERROR_FORM_FACTOR_UNSUPPORTED;
  if (now_ns() < inst->system_unavailable_until) return XR_ERROR_FORM_FACTOR_UNAVAILABLE;
  *id = kSystemId;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetSystemProperties(XrInstance h, XrSystemId id, XrSystemProperties* props) {
  std::lock_guard lock(g_mutex);
  if (!instance_of(h)) return XR_ERROR_HANDLE_INVALID;
  if (id != kSystemId) return XR_ERROR_SYSTEM_INVALID;
  if (!props) return XR_ERROR_VALIDATION_FAILURE;
  props->systemId = kSystemId;
  props->vendorId = 0;
  std::snprintf(props->systemName, sizeof props->systemName, "scanpaint scripted system");
  props->trackingProperties.orientationTracking = XR_TRUE;
  props->trackingProperties.positionTracking = XR_TRUE;
  props->graphicsProperties = {};
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtStringToPath(XrInstance h, const char* text, XrPath* path) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!text || !path) return XR_ERROR_VALIDATION_FAILURE;
  const std::string s = text;
  if (s.empty() || s[0] != '/' || s.back() == '/' || s.find("//") != std::string::npos) return XR_ERROR_PATH_FORMAT_INVALID;
  auto it = inst->path_ids.find(s);
  if (it == inst->path_ids.end()) {
    inst->paths.push_back(s);
    it = inst->path_ids.emplace(s, static_cast<XrPath>(inst->paths.size())).first;
  }
  *path = it->second;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtPathToString(XrInstance h, XrPath path, uint32_t capacity, uint32_t* count, char* buffer) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  const std::string* s = path_string(*inst, path);
  if (!s) return XR_ERROR_PATH_INVALID;
  std::vector<char> chars(s->begin(), s->end());
  chars.push_back('\0');
  return copy_out(chars, capacity, count, buffer);
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateSession(XrInstance h, const XrSessionCreateInfo* info, XrSession* out) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!info || !out || info->type != XR_TYPE_SESSION_CREATE_INFO) return XR_ERROR_VALIDATION_FAILURE;
  if (info->systemId != kSystemId) return XR_ERROR_SYSTEM_INVALID;
  if (now_ns() < inst->system_unavailable_until) return XR_ERROR_SYSTEM_INVALID;
  // Only headless sessions: a graphics binding in the chain is one this runtime cannot give.
  if (info->next) return XR_ERROR_GRAPHICS_DEVICE_INVALID;
  if (!inst->enabled.count(XR_MND_HEADLESS_EXTENSION_NAME)) return XR_ERROR_GRAPHICS_DEVICE_INVALID;
  auto* s = new Session;
  s->instance = inst;
  inst->sessions.insert(s);
  const XrTime now = now_ns();
  queue_state(*s, XR_SESSION_STATE_IDLE, now);
  queue_state(*s, XR_SESSION_STATE_READY, now);
  *out = to_handle<XrSession>(s);
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroySession(XrSession h) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  Instance* inst = s->instance;
  for (auto it = inst->spaces.begin(); it != inst->spaces.end();) {
    if ((*it)->session == s) {
      delete *it;
      it = inst->spaces.erase(it);
    } else {
      ++it;
    }
  }
  // Events still queued for the session name a handle that is going away.
  std::erase_if(inst->events, [s](const XrEventDataBuffer& b) {
    if (b.type != XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED) return false;
    XrEventDataSessionStateChanged e;
    std::memcpy(&e, &b, sizeof e);
    return e.session == to_handle<XrSession>(s);
  });
  inst->sessions.erase(s);
  delete s;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtBeginSession(XrSession h, const XrSessionBeginInfo* info) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info) return XR_ERROR_VALIDATION_FAILURE;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  if (s->running) return XR_ERROR_SESSION_RUNNING;
  if (s->state != XR_SESSION_STATE_READY) return XR_ERROR_SESSION_NOT_READY;
  s->running = true;
  const XrTime now = now_ns();
  if (!s->instance->anchor) s->instance->anchor = now;
  queue_state(*s, XR_SESSION_STATE_SYNCHRONIZED, now);
  queue_state(*s, XR_SESSION_STATE_VISIBLE, now);
  queue_state(*s, XR_SESSION_STATE_FOCUSED, now);
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEndSession(XrSession h) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
  if (s->state != XR_SESSION_STATE_STOPPING) return XR_ERROR_SESSION_NOT_STOPPING;
  s->running = false;
  s->synced = false;
  const XrTime now = now_ns();
  queue_state(*s, XR_SESSION_STATE_IDLE, now);
  if (s->pending_end_fault && s->after_end == FaultKind::exiting) {
    queue_state(*s, XR_SESSION_STATE_EXITING, now);
  } else {
    s->ready_at = now + static_cast<XrTime>(s->recover_s * 1e9);
  }
  s->pending_end_fault = false;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtRequestExitSession(XrSession h) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
  const XrTime now = now_ns();
  queue_state(*s, XR_SESSION_STATE_STOPPING, now);
  s->pending_end_fault = true;
  s->after_end = FaultKind::exiting;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtPollEvent(XrInstance h, XrEventDataBuffer* out) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!out) return XR_ERROR_VALIDATION_FAILURE;
  advance(*inst);
  if (inst->events.empty()) return XR_EVENT_UNAVAILABLE;
  *out = inst->events.front();
  inst->events.pop_front();
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateActionSet(XrInstance h, const XrActionSetCreateInfo* info, XrActionSet* out) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!info || !out) return XR_ERROR_VALIDATION_FAILURE;
  if (info->actionSetName[0] == '\0') return XR_ERROR_NAME_INVALID;
  if (inst->any_attached) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
  auto* set = new ActionSet{inst, info->actionSetName};
  inst->sets.insert(set);
  *out = to_handle<XrActionSet>(set);
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroyActionSet(XrActionSet h) {
  std::lock_guard lock(g_mutex);
  ActionSet* set = set_of(h);
  if (!set) return XR_ERROR_HANDLE_INVALID;
  // Actions stay valid until destroyed or their instance is; the set's record is kept with them.
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateAction(XrActionSet h, const XrActionCreateInfo* info, XrAction* out) {
  std::lock_guard lock(g_mutex);
  ActionSet* set = set_of(h);
  if (!set) return XR_ERROR_HANDLE_INVALID;
  if (!info || !out) return XR_ERROR_VALIDATION_FAILURE;
  if (set->instance->any_attached) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
  if (info->actionName[0] == '\0') return XR_ERROR_NAME_INVALID;
  auto* a = new Action{set, info->actionName, info->actionType, {}};
  for (uint32_t i = 0; i < info->countSubactionPaths; ++i) {
    if (!path_string(*set->instance, info->subactionPaths[i])) {
      delete a;
      return XR_ERROR_PATH_INVALID;
    }
    a->subactions.push_back(info->subactionPaths[i]);
  }
  set->instance->actions.insert(a);
  *out = to_handle<XrAction>(a);
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroyAction(XrAction h) {
  std::lock_guard lock(g_mutex);
  if (!action_of(h)) return XR_ERROR_HANDLE_INVALID;
  return XR_SUCCESS;  // kept until the instance goes, as bindings may name it
}

XRAPI_ATTR XrResult XRAPI_CALL rtSuggestInteractionProfileBindings(XrInstance h,
                                                                  const XrInteractionProfileSuggestedBinding* info) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!info || (info->countSuggestedBindings && !info->suggestedBindings)) return XR_ERROR_VALIDATION_FAILURE;
  if (inst->any_attached) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
  const std::string* profile = path_string(*inst, info->interactionProfile);
  if (!profile) return XR_ERROR_PATH_INVALID;
  const auto& specs = profile_specs();
  auto spec = std::find_if(specs.begin(), specs.end(), [&](const ProfileSpec& s) { return *profile == s.profile; });
  if (spec == specs.end() || (spec->extension && !inst->enabled.count(spec->extension))) {
    log("unsupported interaction profile " + *profile);
    return XR_ERROR_PATH_UNSUPPORTED;
  }
  std::vector<std::pair<Action*, std::string>> bindings;
  for (uint32_t i = 0; i < info->countSuggestedBindings; ++i) {
    Action* a = action_of(info->suggestedBindings[i].action);
    if (!a) return XR_ERROR_HANDLE_INVALID;
    const std::string* binding = path_string(*inst, info->suggestedBindings[i].binding);
    if (!binding) return XR_ERROR_PATH_INVALID;
    if (!binding_allowed(*spec, *binding)) {
      log("binding " + *binding + " is not a path of " + *profile);
      return XR_ERROR_PATH_UNSUPPORTED;
    }
    bindings.emplace_back(a, *binding);
  }
  inst->bindings[*profile] = std::move(bindings);  // a later suggestion for a profile replaces the earlier one
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtAttachSessionActionSets(XrSession h, const XrSessionActionSetsAttachInfo* info) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info) return XR_ERROR_VALIDATION_FAILURE;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  if (s->attached) return XR_ERROR_ACTIONSETS_ALREADY_ATTACHED;
  for (uint32_t i = 0; i < info->countActionSets; ++i) {
    ActionSet* set = set_of(info->actionSets[i]);
    if (!set) return XR_ERROR_HANDLE_INVALID;
    s->attached_sets.insert(set);
  }
  s->attached = true;
  s->instance->any_attached = true;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetCurrentInteractionProfile(XrSession h, XrPath user, XrInteractionProfileState* state) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!state) return XR_ERROR_VALIDATION_FAILURE;
  if (!s->attached) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
  state->interactionProfile = XR_NULL_PATH;
  const std::string* name = path_string(*s->instance, user);
  if (!name) return XR_ERROR_PATH_INVALID;
  auto profile = s->instance->motion.profiles.find(*name);
  if (profile != s->instance->motion.profiles.end() && s->instance->bindings.count(profile->second)) {
    auto id = s->instance->path_ids.find(profile->second);
    if (id != s->instance->path_ids.end()) state->interactionProfile = id->second;
  }
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateReferenceSpace(XrSession h, const XrReferenceSpaceCreateInfo* info, XrSpace* out) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info || !out) return XR_ERROR_VALIDATION_FAILURE;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  if (info->referenceSpaceType != XR_REFERENCE_SPACE_TYPE_LOCAL && info->referenceSpaceType != XR_REFERENCE_SPACE_TYPE_STAGE &&
      info->referenceSpaceType != XR_REFERENCE_SPACE_TYPE_VIEW)
    return XR_ERROR_REFERENCE_SPACE_UNSUPPORTED;
  auto* sp = new Space{s, nullptr, XR_NULL_PATH, info->poseInReferenceSpace};
  s->instance->spaces.insert(sp);
  *out = to_handle<XrSpace>(sp);
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateActionSpace(XrSession h, const XrActionSpaceCreateInfo* info, XrSpace* out) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info || !out) return XR_ERROR_VALIDATION_FAILURE;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  Action* a = action_of(info->action);
  if (!a) return XR_ERROR_HANDLE_INVALID;
  if (a->type != XR_ACTION_TYPE_POSE_INPUT) return XR_ERROR_ACTION_TYPE_MISMATCH;
  if (!valid_subaction(*a, info->subactionPath)) return XR_ERROR_PATH_UNSUPPORTED;
  auto* sp = new Space{s, a, info->subactionPath, info->poseInActionSpace};
  s->instance->spaces.insert(sp);
  *out = to_handle<XrSpace>(sp);
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroySpace(XrSpace h) {
  std::lock_guard lock(g_mutex);
  Space* sp = space_of(h);
  if (!sp) return XR_ERROR_HANDLE_INVALID;
  sp->session->instance->spaces.erase(sp);
  delete sp;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtLocateSpace(XrSpace space, XrSpace base, XrTime time, XrSpaceLocation* location) {
  std::lock_guard lock(g_mutex);
  Space* sp = space_of(space);
  Space* bp = space_of(base);
  if (!sp || !bp) return XR_ERROR_HANDLE_INVALID;
  if (!location || location->type != XR_TYPE_SPACE_LOCATION) return XR_ERROR_VALIDATION_FAILURE;
  if (time <= 0) return XR_ERROR_TIME_INVALID;
  if (sp->session->lost) return XR_ERROR_SESSION_LOST;
  const XrTime now = now_ns();
  if (time > now + kKnownTimeWindow || time < now - kKnownTimeWindow) {
    location->locationFlags = 0;
    location->pose = XrPosef{{0, 0, 0, 1}, {0, 0, 0}};
  } else {
    const PoseKey a = locate(*sp, time);
    const PoseKey b = locate(*bp, time);
    location->locationFlags = a.flags & b.flags;
    location->pose = compose(inverse(b.pose), a.pose);
  }
  Instance& inst = *sp->session->instance;
  if (!inst.locate_log_path.empty() && sp->action) {
    char line[320];
    const XrVector3f& p = location->pose.position;
    std::snprintf(line, sizeof line, "%s %lld %lld %lld %llu %.9g %.9g %.9g\n", sp->action->name.c_str(),
                  static_cast<long long>(time), static_cast<long long>(monotonic_of_xr_time(time)),
                  static_cast<long long>(monotonic_ns()), static_cast<unsigned long long>(location->locationFlags),
                  static_cast<double>(p.x), static_cast<double>(p.y), static_cast<double>(p.z));
    inst.locate_log += line;
  }
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtSyncActions(XrSession h, const XrActionsSyncInfo* info) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info) return XR_ERROR_VALIDATION_FAILURE;
  advance(*s->instance);
  if (s->lost) return XR_ERROR_SESSION_LOST;
  if (!s->running) return XR_ERROR_SESSION_NOT_RUNNING;
  for (uint32_t i = 0; i < info->countActiveActionSets; ++i) {
    ActionSet* set = set_of(info->activeActionSets[i].actionSet);
    if (!set) return XR_ERROR_HANDLE_INVALID;
    if (!s->attached_sets.count(set)) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
  }
  if (s->state != XR_SESSION_STATE_FOCUSED) {
    s->synced = false;
    return XR_SESSION_NOT_FOCUSED;
  }
  s->synced = true;
  s->sync_time = now_ns();
  return XR_SUCCESS;
}

// The value a float or boolean action reads at the last sync; false when inactive.
bool action_value(const Session& s, const XrActionStateGetInfo* info, XrActionType type, float& value, XrResult& result) {
  result = XR_SUCCESS;
  Action* a = action_of(info->action);
  if (!a) {
    result = XR_ERROR_HANDLE_INVALID;
    return false;
  }
  if (a->type != type) {
    result = XR_ERROR_ACTION_TYPE_MISMATCH;
    return false;
  }
  if (!valid_subaction(*a, info->subactionPath)) {
    result = XR_ERROR_PATH_UNSUPPORTED;
    return false;
  }
  if (!s.attached_sets.count(a->set)) {
    result = XR_ERROR_ACTIONSET_NOT_ATTACHED;
    return false;
  }
  if (!s.synced || s.lost) return false;
  const std::string binding = resolve(s, *a, info->subactionPath);
  auto keys = s.instance->motion.values.find(binding);
  if (binding.empty() || keys == s.instance->motion.values.end()) return false;
  const float* v = key_at(keys->second, script_s(*s.instance, s.sync_time));
  if (!v) return false;
  value = *v;
  return true;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetActionStateFloat(XrSession h, const XrActionStateGetInfo* info, XrActionStateFloat* state) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info || !state) return XR_ERROR_VALIDATION_FAILURE;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  float v = 0;
  XrResult r = XR_SUCCESS;
  const bool active = action_value(*s, info, XR_ACTION_TYPE_FLOAT_INPUT, v, r);
  if (XR_FAILED(r)) return r;
  state->isActive = active ? XR_TRUE : XR_FALSE;
  state->currentState = active ? v : 0.0f;
  state->changedSinceLastSync = XR_FALSE;
  state->lastChangeTime = active ? s->sync_time : 0;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetActionStateBoolean(XrSession h, const XrActionStateGetInfo* info,
                                                       XrActionStateBoolean* state) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info || !state) return XR_ERROR_VALIDATION_FAILURE;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  float v = 0;
  XrResult r = XR_SUCCESS;
  const bool active = action_value(*s, info, XR_ACTION_TYPE_BOOLEAN_INPUT, v, r);
  if (XR_FAILED(r)) return r;
  state->isActive = active ? XR_TRUE : XR_FALSE;
  state->currentState = active && v >= 0.5f ? XR_TRUE : XR_FALSE;  // a value path read as a button: half way
  state->changedSinceLastSync = XR_FALSE;
  state->lastChangeTime = active ? s->sync_time : 0;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetActionStatePose(XrSession h, const XrActionStateGetInfo* info, XrActionStatePose* state) {
  std::lock_guard lock(g_mutex);
  Session* s = session_of(h);
  if (!s) return XR_ERROR_HANDLE_INVALID;
  if (!info || !state) return XR_ERROR_VALIDATION_FAILURE;
  if (s->lost) return XR_ERROR_SESSION_LOST;
  Action* a = action_of(info->action);
  if (!a) return XR_ERROR_HANDLE_INVALID;
  if (a->type != XR_ACTION_TYPE_POSE_INPUT) return XR_ERROR_ACTION_TYPE_MISMATCH;
  if (!valid_subaction(*a, info->subactionPath)) return XR_ERROR_PATH_UNSUPPORTED;
  if (!s->attached_sets.count(a->set)) return XR_ERROR_ACTIONSET_NOT_ATTACHED;
  state->isActive = s->synced && !resolve(*s, *a, info->subactionPath).empty() ? XR_TRUE : XR_FALSE;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtConvertTimespecTimeToTimeKHR(XrInstance h, const struct timespec* ts, XrTime* time) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!inst->enabled.count(XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME)) return XR_ERROR_FUNCTION_UNSUPPORTED;
  if (!ts || !time) return XR_ERROR_VALIDATION_FAILURE;
  if (ts->tv_nsec < 0 || ts->tv_nsec >= 1000000000) return XR_ERROR_VALIDATION_FAILURE;
  *time = xr_time_of_monotonic(static_cast<XrTime>(ts->tv_sec) * 1000000000 + ts->tv_nsec);
  if (*time <= 0) return XR_ERROR_TIME_INVALID;
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtConvertTimeToTimespecTimeKHR(XrInstance h, XrTime time, struct timespec* ts) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!inst->enabled.count(XR_KHR_CONVERT_TIMESPEC_TIME_EXTENSION_NAME)) return XR_ERROR_FUNCTION_UNSUPPORTED;
  if (!ts) return XR_ERROR_VALIDATION_FAILURE;
  const XrTime monotonic = monotonic_of_xr_time(time);
  if (time <= 0 || monotonic < 0) return XR_ERROR_TIME_INVALID;
  ts->tv_sec = static_cast<time_t>(monotonic / 1000000000);
  ts->tv_nsec = static_cast<long>(monotonic % 1000000000);
  return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateViveTrackerPathsHTCX(XrInstance h, uint32_t capacity, uint32_t* count,
                                                               XrViveTrackerPathsHTCX* paths) {
  std::lock_guard lock(g_mutex);
  Instance* inst = instance_of(h);
  if (!inst) return XR_ERROR_HANDLE_INVALID;
  if (!inst->enabled.count(kViveTrackerExtension)) return XR_ERROR_FUNCTION_UNSUPPORTED;
  auto intern = [inst](const std::string& s) {
    auto it = inst->path_ids.find(s);
    if (it != inst->path_ids.end()) return it->second;
    inst->paths.push_back(s);
    return inst->path_ids.emplace(s, static_cast<XrPath>(inst->paths.size())).first->second;
  };
  std::vector<XrViveTrackerPathsHTCX> out;
  const std::string prefix = "/user/vive_tracker_htcx/role/";
  for (const auto& [user, profile] : inst->motion.profiles) {
    if (user.compare(0, prefix.size(), prefix) != 0) continue;
    out.push_back({XR_TYPE_VIVE_TRACKER_PATHS_HTCX, nullptr,
                   intern("/devices/scanpaint/vive_tracker_" + user.substr(prefix.size())), intern(user)});
  }
  return copy_out(out, capacity, count, paths);
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetInstanceProcAddr(XrInstance instance, const char* name, PFN_xrVoidFunction* function);

struct Entry {
  const char* name;
  PFN_xrVoidFunction function;
  bool without_instance;  // may be asked for with XR_NULL_HANDLE
};
#define SCANPAINT_RT_ENTRY(api, impl, free) {api, reinterpret_cast<PFN_xrVoidFunction>(impl), free}
const Entry kEntries[] = {
    SCANPAINT_RT_ENTRY("xrGetInstanceProcAddr", rtGetInstanceProcAddr, true),
    SCANPAINT_RT_ENTRY("xrEnumerateInstanceExtensionProperties", rtEnumerateInstanceExtensionProperties, true),
    SCANPAINT_RT_ENTRY("xrEnumerateApiLayerProperties", rtEnumerateApiLayerProperties, true),
    SCANPAINT_RT_ENTRY("xrCreateInstance", rtCreateInstance, true),
    SCANPAINT_RT_ENTRY("xrDestroyInstance", rtDestroyInstance, false),
    SCANPAINT_RT_ENTRY("xrGetInstanceProperties", rtGetInstanceProperties, false),
    SCANPAINT_RT_ENTRY("xrResultToString", rtResultToString, false),
    SCANPAINT_RT_ENTRY("xrStructureTypeToString", rtStructureTypeToString, false),
    SCANPAINT_RT_ENTRY("xrGetSystem", rtGetSystem, false),
    SCANPAINT_RT_ENTRY("xrGetSystemProperties", rtGetSystemProperties, false),
    SCANPAINT_RT_ENTRY("xrStringToPath", rtStringToPath, false),
    SCANPAINT_RT_ENTRY("xrPathToString", rtPathToString, false),
    SCANPAINT_RT_ENTRY("xrCreateSession", rtCreateSession, false),
    SCANPAINT_RT_ENTRY("xrDestroySession", rtDestroySession, false),
    SCANPAINT_RT_ENTRY("xrBeginSession", rtBeginSession, false),
    SCANPAINT_RT_ENTRY("xrEndSession", rtEndSession, false),
    SCANPAINT_RT_ENTRY("xrRequestExitSession", rtRequestExitSession, false),
    SCANPAINT_RT_ENTRY("xrPollEvent", rtPollEvent, false),
    SCANPAINT_RT_ENTRY("xrCreateActionSet", rtCreateActionSet, false),
    SCANPAINT_RT_ENTRY("xrDestroyActionSet", rtDestroyActionSet, false),
    SCANPAINT_RT_ENTRY("xrCreateAction", rtCreateAction, false),
    SCANPAINT_RT_ENTRY("xrDestroyAction", rtDestroyAction, false),
    SCANPAINT_RT_ENTRY("xrSuggestInteractionProfileBindings", rtSuggestInteractionProfileBindings, false),
    SCANPAINT_RT_ENTRY("xrAttachSessionActionSets", rtAttachSessionActionSets, false),
    SCANPAINT_RT_ENTRY("xrGetCurrentInteractionProfile", rtGetCurrentInteractionProfile, false),
    SCANPAINT_RT_ENTRY("xrCreateReferenceSpace", rtCreateReferenceSpace, false),
    SCANPAINT_RT_ENTRY("xrCreateActionSpace", rtCreateActionSpace, false),
    SCANPAINT_RT_ENTRY("xrDestroySpace", rtDestroySpace, false),
    SCANPAINT_RT_ENTRY("xrLocateSpace", rtLocateSpace, false),
    SCANPAINT_RT_ENTRY("xrSyncActions", rtSyncActions, false),
    SCANPAINT_RT_ENTRY("xrGetActionStateFloat", rtGetActionStateFloat, false),
    SCANPAINT_RT_ENTRY("xrGetActionStateBoolean", rtGetActionStateBoolean, false),
    SCANPAINT_RT_ENTRY("xrGetActionStatePose", rtGetActionStatePose, false),
    SCANPAINT_RT_ENTRY("xrConvertTimespecTimeToTimeKHR", rtConvertTimespecTimeToTimeKHR, false),
    SCANPAINT_RT_ENTRY("xrConvertTimeToTimespecTimeKHR", rtConvertTimeToTimespecTimeKHR, false),
    SCANPAINT_RT_ENTRY("xrEnumerateViveTrackerPathsHTCX", rtEnumerateViveTrackerPathsHTCX, false),
};
#undef SCANPAINT_RT_ENTRY

XRAPI_ATTR XrResult XRAPI_CALL rtGetInstanceProcAddr(XrInstance instance, const char* name, PFN_xrVoidFunction* function) {
  if (!name || !function) return XR_ERROR_VALIDATION_FAILURE;
  *function = nullptr;
  if (instance != XR_NULL_HANDLE) {
    std::lock_guard lock(g_mutex);
    if (!instance_of(instance)) return XR_ERROR_HANDLE_INVALID;
  }
  for (const Entry& e : kEntries) {
    if (std::strcmp(e.name, name) != 0) continue;
    if (instance == XR_NULL_HANDLE && !e.without_instance) return XR_ERROR_HANDLE_INVALID;
    *function = e.function;
    return XR_SUCCESS;
  }
  return XR_ERROR_FUNCTION_UNSUPPORTED;
}

}  // namespace scanpaint_test_runtime

extern "C" XrResult xrNegotiateLoaderRuntimeInterface(const XrNegotiateLoaderInfo* loaderInfo,
                                                     XrNegotiateRuntimeRequest* runtimeRequest) {
  using namespace scanpaint_test_runtime;
  if (!loaderInfo || !runtimeRequest || loaderInfo->structType != XR_LOADER_INTERFACE_STRUCT_LOADER_INFO ||
      loaderInfo->structVersion != kLoaderInfoStructVersion || loaderInfo->structSize != sizeof(XrNegotiateLoaderInfo) ||
      runtimeRequest->structType != XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST ||
      runtimeRequest->structVersion != kRuntimeInfoStructVersion ||
      runtimeRequest->structSize != sizeof(XrNegotiateRuntimeRequest) ||
      loaderInfo->minInterfaceVersion > kLoaderRuntimeInterfaceVersion ||
      loaderInfo->maxInterfaceVersion < kLoaderRuntimeInterfaceVersion ||
      loaderInfo->maxApiVersion < XR_MAKE_VERSION(1, 0, 0) || loaderInfo->minApiVersion > XR_MAKE_VERSION(1, 0, 0xffffffffu)) {
    log("loader negotiation refused (unexpected structs or versions)");
    return XR_ERROR_INITIALIZATION_FAILED;
  }
  runtimeRequest->runtimeInterfaceVersion = kLoaderRuntimeInterfaceVersion;
  runtimeRequest->runtimeApiVersion = XR_CURRENT_API_VERSION;
  runtimeRequest->getInstanceProcAddr = rtGetInstanceProcAddr;
  return XR_SUCCESS;
}
