#include "tracking/source_spec.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <system_error>

#include "core/errors.h"
#include "tracking/dtrack_source.h"
#include "tracking/fastrak_source.h"
#include "tracking/opentrack_source.h"
#ifdef SCANPAINT_HAVE_OPENXR
#include "tracking/openxr_source.h"
#endif
#include "tracking/replay_source.h"
#include "tracking/vrpn_source.h"

namespace scanpaint::tracking {
namespace {

[[noreturn]] void spec_error(const SourceSpec& spec, const std::string& message) {
  throw InvalidInput("source '" + spec.text + "': " + message);
}

// The options of one spec, each to be taken once by the kind's reader; what is left over is refused.
class SpecOptions {
 public:
  SpecOptions(const SourceSpec& spec, std::vector<std::string_view> keys) : spec_(spec), keys_(std::move(keys)) {
    for (const auto& [key, value] : spec.options) {
      if (std::find(keys_.begin(), keys_.end(), key) == keys_.end()) {
        std::string accepted;
        for (const std::string_view k : keys_) accepted += (accepted.empty() ? "" : ", ") + std::string(k);
        spec_error(spec, "unknown key '" + key + "' for " + spec.kind +
                             (accepted.empty() ? " (it takes none)" : " (accepted: " + accepted + ")"));
      }
    }
  }
  const std::string* find(std::string_view key) const {
    for (const auto& [k, v] : spec_.options)
      if (k == key) return &v;
    return nullptr;
  }
  template <class Int>
  Int integer(std::string_view key, Int fallback, Int lo, Int hi) const {
    const std::string* v = find(key);
    return v ? parse_integer<Int>(*v, key, lo, hi) : fallback;
  }
  template <class Int>
  Int parse_integer(std::string_view text, std::string_view what, Int lo, Int hi) const {
    Int value{};
    auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ptr != text.data() + text.size() || ec != std::errc() || value < lo || value > hi) {
      spec_error(spec_, std::string(what) + " '" + std::string(text) + "' is not a whole number from " +
                            std::to_string(lo) + " to " + std::to_string(hi));
    }
    return value;
  }
  double number(std::string_view key, double fallback, double lo, double hi) const {
    const std::string* v = find(key);
    if (!v) return fallback;
    double value = 0;
    auto [ptr, ec] = std::from_chars(v->data(), v->data() + v->size(), value);
    if (v->empty() || ptr != v->data() + v->size() || ec != std::errc() || !std::isfinite(value) || value < lo ||
        value > hi) {
      spec_error(spec_, std::string(key) + " '" + *v + "' is not a number from " + std::to_string(lo) + " to " +
                            std::to_string(hi));
    }
    return value;
  }
  LengthUnit units(LengthUnit fallback, std::initializer_list<LengthUnit> allowed) const {
    const std::string* v = find("units");
    if (!v) return fallback;
    LengthUnit u = LengthUnit::unknown;
    try {
      u = parse_length_unit(*v);
    } catch (const InvalidInput&) {
    }
    if (std::find(allowed.begin(), allowed.end(), u) == allowed.end()) {
      std::string names;
      for (const LengthUnit a : allowed) names += (names.empty() ? "" : ", ") + std::string(to_string(a));
      spec_error(spec_, "units '" + *v + "' not accepted (" + names + ")");
    }
    return u;
  }

 private:
  const SourceSpec& spec_;
  std::vector<std::string_view> keys_;
};

std::unique_ptr<PoseSource> open_fastrak(const SourceSpec& spec) {
  const SpecOptions o(spec, {"baud", "stations", "units", "stylus"});
  if (spec.target.empty()) spec_error(spec, "name the serial port (fastrak:/dev/ttyUSB0)");
  FastrakConfig config;
  config.port = spec.target;
  config.baud = o.integer<int>("baud", config.baud, 0, 4'000'000);
  if (const std::string* stations = o.find("stations")) {
    config.stations.clear();
    std::string_view rest = *stations;
    while (true) {
      const std::size_t comma = rest.find(',');
      config.stations.push_back(o.parse_integer<int>(rest.substr(0, comma), "station", 1, 4));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
  }
  config.stylus_station = o.integer<int>("stylus", 1, 1, 4);
  config.units = o.units(LengthUnit::in, {LengthUnit::in, LengthUnit::cm});
  return std::make_unique<FastrakSource>(config);
}

std::unique_ptr<PoseSource> open_opentrack(const SourceSpec& spec) {
  const SpecOptions o(spec, {"pressed"});
  OpenTrackConfig config;
  // TARGET is PORT, ADDRESS or ADDRESS:PORT.
  std::string_view target = spec.target;
  const std::size_t colon = target.rfind(':');
  std::string_view port = target, address;
  if (colon != std::string_view::npos) {
    address = target.substr(0, colon);
    port = target.substr(colon + 1);
  } else if (target.find('.') != std::string_view::npos) {
    address = target;
    port = {};
  }
  if (!address.empty()) config.address = std::string(address);
  if (!port.empty()) config.port = o.parse_integer<std::uint16_t>(port, "port", 0, 65535);
  config.pressed = o.integer<int>("pressed", 0, 0, 1) == 1;
  return std::make_unique<OpenTrackSource>(config);
}

std::unique_ptr<PoseSource> open_replay(const SourceSpec& spec) {
  const SpecOptions o(spec, {"speed", "units", "loop"});
  if (spec.target.empty()) spec_error(spec, "name the pose log (replay:POSES.csv)");
  ReplayConfig config;
  config.speed = o.number("speed", 1.0, 0.0, 1000.0);
  config.units = o.units(LengthUnit::in, {LengthUnit::in, LengthUnit::cm, LengthUnit::mm, LengthUnit::m});
  config.loop = o.integer<int>("loop", 0, 0, 1) == 1;
  return std::make_unique<ReplaySource>(std::filesystem::path(spec.target), config);
}

#ifdef SCANPAINT_HAVE_OPENXR
template <class Enum, std::size_t N>
Enum openxr_choice(const SourceSpec& spec, const SpecOptions& o, std::string_view key, Enum fallback,
                   const std::pair<std::string_view, Enum> (&names)[N]) {
  const std::string* v = o.find(key);
  if (!v) return fallback;
  std::string accepted;
  for (const auto& [name, value] : names) {
    if (name == *v) return value;
    accepted += (accepted.empty() ? "" : ", ") + std::string(name);
  }
  spec_error(spec, std::string(key) + " '" + *v + "' not accepted (" + accepted + ")");
}

// openxr[?stylus=controller|vive-tracker|mx-ink&hand=left|right&pose=aim|grip|tip&role=ROLE&object=ROLE&
//        button=trigger|squeeze|select|tip&space=stage|local&rate=HZ]
std::unique_ptr<PoseSource> open_openxr(const SourceSpec& spec) {
  const SpecOptions o(spec, {"stylus", "hand", "pose", "role", "object", "button", "space", "rate"});
  if (!spec.target.empty()) spec_error(spec, "openxr takes no target (the runtime is the system's, or XR_RUNTIME_JSON)");
  OpenXrConfig c;
  c.stylus = openxr_choice(spec, o, "stylus", c.stylus,
                           {std::pair<std::string_view, OpenXrStylusDevice>{"controller", OpenXrStylusDevice::controller},
                            {"vive-tracker", OpenXrStylusDevice::vive_tracker},
                            {"mx-ink", OpenXrStylusDevice::mx_ink}});
  c.hand = openxr_choice(spec, o, "hand", c.hand,
                         {std::pair<std::string_view, OpenXrHand>{"left", OpenXrHand::left}, {"right", OpenXrHand::right}});
  // The MX Ink's natural pose and button are its tip and tip force; a VIVE tracker has only its grip.
  if (c.stylus == OpenXrStylusDevice::mx_ink) {
    c.pose = OpenXrPose::tip;
    c.button = OpenXrButton::tip;
  } else if (c.stylus == OpenXrStylusDevice::vive_tracker) {
    c.pose = OpenXrPose::grip;
  }
  c.pose = openxr_choice(spec, o, "pose", c.pose,
                         {std::pair<std::string_view, OpenXrPose>{"aim", OpenXrPose::aim}, {"grip", OpenXrPose::grip},
                          {"tip", OpenXrPose::tip}});
  if (const std::string* role = o.find("role")) c.stylus_tracker_role = *role;
  if (const std::string* role = o.find("object")) c.object_tracker_role = *role;
  c.button = openxr_choice(spec, o, "button", c.button,
                           {std::pair<std::string_view, OpenXrButton>{"trigger", OpenXrButton::trigger},
                            {"squeeze", OpenXrButton::squeeze},
                            {"select", OpenXrButton::select},
                            {"tip", OpenXrButton::tip}});
  c.space = openxr_choice(spec, o, "space", c.space,
                          {std::pair<std::string_view, OpenXrSpace>{"stage", OpenXrSpace::stage},
                           {"local", OpenXrSpace::local}});
  c.poll_rate_hz = o.number("rate", c.poll_rate_hz, 1.0, 2000.0);
  return std::make_unique<OpenXrSource>(c);
}
#endif

// vrpn:Tracker0@host[:port][?stylus=0&object=1&button=Button0&paint=0]
std::unique_ptr<PoseSource> open_vrpn(const SourceSpec& spec) {
  const SpecOptions o(spec, {"stylus", "object", "button", "paint"});
  if (spec.target.empty()) spec_error(spec, "name the tracker as VRPN does (vrpn:Tracker0@localhost)");
  VrpnConfig c;
  c.tracker = spec.target;
  c.stylus_sensor = o.integer<int>("stylus", 0, 0, 65535);
  if (o.find("object")) c.object_sensor = o.integer<int>("object", 0, 0, 65535);
  if (const std::string* button = o.find("button")) c.button = *button;
  c.paint_button = o.integer<int>("paint", 0, 0, 255);
  return std::make_unique<VrpnSource>(c);
}

// dtrack[:[ADDRESS:]PORT][?stylus=ID&flystick=0|1&object=ID&button=N&force=CONTROLLER&pressed=0|1]
std::unique_ptr<PoseSource> open_dtrack(const SourceSpec& spec) {
  const SpecOptions o(spec, {"stylus", "flystick", "object", "button", "force", "pressed"});
  DTrackConfig c;
  std::string_view target = spec.target;
  const std::size_t colon = target.rfind(':');
  std::string_view port = target;
  if (colon != std::string_view::npos) {
    c.address = std::string(target.substr(0, colon));
    port = target.substr(colon + 1);
  } else if (target.find('.') != std::string_view::npos) {
    c.address = std::string(target);
    port = {};
  }
  if (!port.empty()) c.port = o.parse_integer<std::uint16_t>(port, "port", 0, 65535);
  c.stylus_id = o.integer<int>("stylus", 0, 0, 1 << 20);
  c.stylus_kind = o.integer<int>("flystick", 0, 0, 1) ? DTrackStylusKind::flystick : DTrackStylusKind::body;
  if (o.find("object")) c.object_body_id = o.integer<int>("object", 0, 0, 1 << 20);
  c.paint_button = o.integer<int>("button", 0, 0, 15);
  if (o.find("force")) c.force_controller = o.integer<int>("force", 0, 0, 7);
  c.pressed = o.integer<int>("pressed", 0, 0, 1) == 1;
  return std::make_unique<DTrackSource>(c);
}

struct Kind {
  std::string_view name;
  std::string_view help;
  std::function<std::unique_ptr<PoseSource>(const SourceSpec&)> open;
};

const std::vector<Kind>& kinds() {
  static const std::vector<Kind> all = {
      {"fastrak", "fastrak:PORT[?baud=115200&stations=1,2&stylus=1&units=in|cm]", open_fastrak},
      {"opentrack", "opentrack[:ADDRESS][:PORT][?pressed=0|1]  (default 127.0.0.1:4242)", open_opentrack},
      {"replay", "replay:POSES.csv[?speed=1&loop=0|1&units=in|cm|mm|m]  (speed 0: as fast as read)", open_replay},
      {"dtrack",
       "dtrack[:[ADDRESS:]PORT][?stylus=ID&object=ID&flystick=0|1&button=N&force=CONTROLLER&pressed=0|1]  "
       "(default 0.0.0.0:5000: every interface, the controller is another machine)",
       open_dtrack},
      {"vrpn",
       "vrpn:Tracker0@host[:3883][?stylus=SENSOR&object=SENSOR&button=Button0&paint=N]  (tcp://host:port to skip the "
       "UDP call back)",
       open_vrpn},
#ifdef SCANPAINT_HAVE_OPENXR
      {"openxr",
       "openxr[?stylus=controller|vive-tracker|mx-ink&hand=right&pose=aim|grip|tip&button=trigger|squeeze|select|tip"
       "&role=ROLE&object=ROLE&space=stage|local&rate=250]",
       open_openxr},
#endif
  };
  return all;
}

}  // namespace

SourceSpec parse_source_spec(std::string_view text) {
  SourceSpec spec;
  spec.text = std::string(text);
  const std::size_t query = text.find('?');
  const std::string_view head = text.substr(0, query);
  const std::size_t colon = head.find(':');
  spec.kind = std::string(head.substr(0, colon));
  if (colon != std::string_view::npos) spec.target = std::string(head.substr(colon + 1));
  if (spec.kind.empty()) spec_error(spec, "no source kind (known: " + known_source_kinds() + ")");
  if (query != std::string_view::npos) {
    std::string_view rest = text.substr(query + 1);
    while (!rest.empty()) {
      const std::size_t amp = rest.find('&');
      const std::string_view item = rest.substr(0, amp);
      const std::size_t eq = item.find('=');
      if (eq == std::string_view::npos || eq == 0) spec_error(spec, "option '" + std::string(item) + "' is not KEY=VALUE");
      std::string key(item.substr(0, eq));
      for (const auto& [k, v] : spec.options)
        if (k == key) spec_error(spec, "key '" + key + "' given twice");
      spec.options.emplace_back(std::move(key), std::string(item.substr(eq + 1)));
      if (amp == std::string_view::npos) break;
      rest.remove_prefix(amp + 1);
    }
  }
  return spec;
}

std::unique_ptr<PoseSource> open_source(const SourceSpec& spec) {
  for (const Kind& k : kinds())
    if (k.name == spec.kind) return k.open(spec);
  spec_error(spec, "unknown source kind '" + spec.kind + "' (known: " + known_source_kinds() + ")");
}

std::string known_source_kinds() {
  std::string out;
  for (const Kind& k : kinds()) out += (out.empty() ? "" : ", ") + std::string(k.name);
  return out;
}

std::string source_spec_help() {
  std::string out;
  for (const Kind& k : kinds()) out += "  " + std::string(k.help) + "\n";
  return out;
}

}  // namespace scanpaint::tracking
