#include "tracking/openxr_motion.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <locale>
#include <sstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/errors.h"
#include "tracking/openxr_source.h"

namespace scanpaint::tracking {
namespace openxr_motion_detail {

void check_path(const std::string& path) {
  if (path.empty() || path.find_first_of(" \t\r\n#") != std::string::npos)
    throw InvalidInput("openxr motion: unusable path '" + path + "'");
}

void put(std::string& out, double v) {
  if (!std::isfinite(v)) throw InvalidInput("openxr motion: a non-finite number");
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, " %.9g", v);
  out += buffer;
}

const char* fault_name(OpenXrFaultKind kind) {
  switch (kind) {
    case OpenXrFaultKind::stopping:
      return "stopping";
    case OpenXrFaultKind::exiting:
      return "exiting";
    case OpenXrFaultKind::loss_pending:
      return "loss_pending";
  }
  return "stopping";
}

void write_atomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path temp = path.string() + ".tmp";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(temp, std::string("cannot create: ") + std::strerror(errno));
    out << text;
    out.flush();
    if (!out) throw IoError(temp, "write failed");
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) throw IoError(path, "cannot replace: " + ec.message());
}

}  // namespace openxr_motion_detail

std::string format_openxr_motion(const OpenXrMotion& motion) {
  using namespace openxr_motion_detail;
  std::string out = "scanpaint-openxr-motion 1\n";
  if (motion.extensions) {
    out += "extensions";
    for (const std::string& e : *motion.extensions) {
      check_path(e);
      out += " " + e;
    }
    out += "\n";
  }
  for (const auto& [user, profile] : motion.profiles) {
    check_path(user);
    check_path(profile);
    out += "profile " + user + " " + profile + "\n";
  }
  for (const OpenXrMotionFault& f : motion.faults) {
    out += "fault";
    put(out, f.at_s);
    out += std::string(" ") + fault_name(f.kind);
    put(out, f.recover_s);
    out += "\n";
  }
  double last_t = -INFINITY;
  for (const OpenXrMotionFrame& frame : motion.frames) {
    if (!(frame.t_s >= last_t)) throw InvalidInput("openxr motion: frame times go backwards");
    last_t = frame.t_s;
    out += "frame";
    put(out, frame.t_s);
    out += "\n";
    for (const OpenXrMotionPose& p : frame.poses) {
      check_path(p.path);
      out += "pose " + p.path + " " + std::to_string(p.flags);
      for (int i = 0; i < 3; ++i) put(out, p.position_m[i]);
      const Eigen::Quaterniond q = p.orientation.normalized();
      put(out, q.x());
      put(out, q.y());
      put(out, q.z());
      put(out, q.w());
      out += "\n";
    }
    for (const auto& [path, value] : frame.values) {
      check_path(path);
      out += "value " + path;
      put(out, value);
      out += "\n";
    }
  }
  return out;
}

void write_openxr_motion(const OpenXrMotion& motion, const std::filesystem::path& path) {
  openxr_motion_detail::write_atomically(path, format_openxr_motion(motion));
}

void write_openxr_runtime_manifest(const std::filesystem::path& manifest, const std::filesystem::path& library,
                                   const std::filesystem::path& motion) {
  nlohmann::json j;
  j["file_format_version"] = "1.0.0";
  j["runtime"]["name"] = "scanpaint test runtime";
  j["runtime"]["library_path"] = std::filesystem::absolute(library).string();
  j["runtime"]["scanpaint_motion"] = std::filesystem::absolute(motion).string();
  openxr_motion_detail::write_atomically(manifest, j.dump(2) + "\n");
}

float openxr_world_force(double t_s, bool pressed, double scale) {
  if (!pressed) return 0.0f;
  return static_cast<float>(scale * (0.55 + 0.4 * std::sin(2 * std::numbers::pi * t_s / 1.7)));
}

OpenXrMotion openxr_motion_from_world(const VirtualWorld& world, const OpenXrWorldOptions& options) {
  if (!(options.rate_hz > 0) || !std::isfinite(options.rate_hz))
    throw InvalidInput("openxr motion: the rate must be positive");
  const double duration = options.duration_s > 0 ? options.duration_s : world.script_duration_s() + 0.5;
  const std::string& user = options.stylus_user_path;
  const bool tracker = user.rfind("/user/vive_tracker_htcx/", 0) == 0;
  OpenXrMotion motion;
  motion.extensions = options.extensions;
  motion.faults = options.faults;
  motion.profiles.emplace_back(user, options.stylus_profile);
  std::string object_user;
  if (options.object_role) {
    object_user = "/user/vive_tracker_htcx/role/" + *options.object_role;
    motion.profiles.emplace_back(object_user, "/interaction_profiles/htc/vive_tracker_htcx");
  }
  const Eigen::Quaterniond sensor_from_device = openxr_device_from_sensor().conjugate();
  constexpr double kMetresPerInch = 0.0254;
  const auto frames = static_cast<std::size_t>(std::ceil(duration * options.rate_hz)) + 1;
  motion.frames.reserve(frames);
  for (std::size_t k = 0; k < frames; ++k) {
    OpenXrMotionFrame frame;
    frame.t_s = static_cast<double>(k) / options.rate_hz;
    const HandState hand = world.hand(frame.t_s);
    const Eigen::Quaterniond device = (hand.orientation * sensor_from_device).normalized();
    const Eigen::Vector3d tip_m = hand.tip * kMetresPerInch;
    const Eigen::Vector3d grip_m = tip_m - options.grip_behind_tip_m * (hand.orientation * Eigen::Vector3d::UnitX());
    bool lost = false;
    for (const auto& [from, to] : options.lost_spans) lost = lost || (frame.t_s >= from && frame.t_s < to);
    const std::uint32_t flags = lost ? options.lost_flags : kOpenXrAllLocationFlags;
    auto pose = [&](const std::string& component, const Eigen::Vector3d& p) {
      const Eigen::Vector3d far = p + Eigen::Vector3d(100, 100, 100);
      frame.poses.push_back({user + "/input/" + component, flags, lost ? far : p, device});
    };
    if (tracker) {
      pose("grip/pose", tip_m);
    } else {
      pose("aim/pose", tip_m);
      pose("grip/pose", grip_m);
      pose("tip_logitech/pose", tip_m);
    }
    const float click = hand.pressed ? 1.0f : 0.0f;
    auto value = [&](const std::string& component, float v) { frame.values.emplace_back(user + "/input/" + component, v); };
    value("trigger/value", openxr_world_force(frame.t_s, hand.pressed, 1.0));
    value("trigger/click", click);
    value("select/click", click);
    if (tracker) {
      value("squeeze/click", click);
    } else {
      value("squeeze/value", openxr_world_force(frame.t_s, hand.pressed, 0.8));
      value("tip_logitech/force", openxr_world_force(frame.t_s, hand.pressed, 0.9));
      value("cluster_middle_logitech/force", openxr_world_force(frame.t_s, hand.pressed, 0.7));
      value("cluster_front_logitech/click", click);
    }
    if (options.object_role) {
      const RigidPose sensor = world.object_sensor(frame.t_s);
      frame.poses.push_back({object_user + "/input/grip/pose", kOpenXrAllLocationFlags, sensor.position * kMetresPerInch,
                             (sensor.orientation * sensor_from_device).normalized()});
    }
    motion.frames.push_back(std::move(frame));
  }
  return motion;
}

std::vector<OpenXrLocateRecord> read_openxr_locate_log(const std::filesystem::path& path) {
  std::vector<OpenXrLocateRecord> out;
  std::ifstream in(path);
  if (!in) return out;
  std::string line;
  std::uint64_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    std::istringstream fields(line);
    fields.imbue(std::locale::classic());
    OpenXrLocateRecord r;
    fields >> r.action >> r.xr_time >> r.monotonic_ns >> r.answered_ns >> r.flags >> r.position_m.x() >> r.position_m.y() >>
        r.position_m.z();
    std::string rest;
    if (!fields || (fields >> rest) || !r.position_m.allFinite())
      throw IoError(path, "not a locate record (ACTION XRTIME MONOTONIC_NS ANSWERED_NS FLAGS X Y Z): '" + line + "'",
                    FileLocation{number, std::nullopt});
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace scanpaint::tracking
