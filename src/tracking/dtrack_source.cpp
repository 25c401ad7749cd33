#include "tracking/dtrack_source.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "core/errors.h"

namespace scanpaint::tracking {
namespace dtrack_source_detail {

void check_config(const DTrackConfig& c) {
  if (c.stylus_id < 0) throw InvalidInput("dtrack: the stylus id must be 0 or more");
  if (c.object_body_id && *c.object_body_id < 0) throw InvalidInput("dtrack: the object's body id must be 0 or more");
  if (c.stylus_kind == DTrackStylusKind::body && c.object_body_id && *c.object_body_id == c.stylus_id) {
    throw InvalidInput("dtrack: the stylus and the object cannot be the same body (" + std::to_string(c.stylus_id) + ")");
  }
  if (c.paint_button < 0 || c.paint_button >= dtrack::kMaxFlystickButtons) {
    throw InvalidInput("dtrack: the paint button must be 0.." + std::to_string(dtrack::kMaxFlystickButtons - 1));
  }
  if (c.force_controller) {
    if (c.stylus_kind != DTrackStylusKind::flystick) throw InvalidInput("dtrack: a force controller needs a Flystick stylus");
    if (*c.force_controller < 0 || *c.force_controller >= dtrack::kMaxFlystickControllers) {
      throw InvalidInput("dtrack: the force controller must be 0.." + std::to_string(dtrack::kMaxFlystickControllers - 1));
    }
  }
  if (c.silence_timeout.count() <= 0) throw InvalidInput("dtrack: the silence timeout must be positive");
}

std::optional<PoseSample> pose_of(const Eigen::Vector3d& position_mm, const Eigen::Matrix3d& rotation, int station,
                                  const char* role, std::string& error) {
  const auto q = dtrack::rotation_to_quaternion(rotation);
  if (!q) {
    error = std::string(role) + ": the rotation block is not a rotation matrix";
    return std::nullopt;
  }
  PoseSample s;
  s.station = station;
  s.position = position_mm;
  s.orientation = *q;
  return s;
}

}  // namespace dtrack_source_detail

DTrackFrameSamples samples_from_dtrack_frame(const dtrack::Frame& frame, const DTrackConfig& config) {
  using dtrack_source_detail::pose_of;
  DTrackFrameSamples out;
  if (config.stylus_kind == DTrackStylusKind::body) {
    const dtrack::Body* b = frame.body(config.stylus_id);
    if (b && b->quality >= 0) {
      out.stylus = pose_of(b->position_mm, b->rotation, kDTrackStylusStation, "stylus body", out.error);
      if (out.stylus) out.stylus->pressed = config.pressed;
    }
  } else {
    const dtrack::Flystick* f = frame.flystick(config.stylus_id);
    // Not tracked: quality -1 and an all-zero matrix; the buttons are still valid, but without a pose there
    // is nothing to paint at.
    if (f && f->tracked()) {
      out.stylus = pose_of(f->position_mm, f->rotation, kDTrackStylusStation, "stylus Flystick", out.error);
      if (out.stylus) {
        out.stylus->pressed = f->pressed(config.paint_button);
        if (config.force_controller && static_cast<std::size_t>(*config.force_controller) < f->controllers.size()) {
          out.stylus->force = static_cast<float>(std::clamp(f->controllers[static_cast<std::size_t>(*config.force_controller)], 0.0, 1.0));
          out.stylus->status |= pose_status::kForce;
        }
      }
    }
  }
  if (config.object_body_id) {
    const dtrack::Body* b = frame.body(*config.object_body_id);
    if (b && b->quality >= 0) {
      std::string error;
      out.object = pose_of(b->position_mm, b->rotation, kDTrackObjectStation, "object body", error);
      if (!error.empty()) out.error = out.error.empty() ? error : out.error + "; " + error;
    }
  }
  return out;
}

DTrackSource::DTrackSource(DTrackConfig config) : PoseSource(config.queue_capacity), config_(std::move(config)) {
  dtrack_source_detail::check_config(config_);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(config_.port);
  if (::inet_pton(AF_INET, config_.address.c_str(), &addr.sin_addr) != 1) {
    throw InvalidInput("dtrack: '" + config_.address + "' is not an IPv4 address");
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw IoError(name(), std::string("cannot create a UDP socket: ") + std::strerror(errno));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw IoError(name(), std::string("cannot bind: ") + std::strerror(error));
  }
  socklen_t len = sizeof addr;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  bound_port_ = ntohs(addr.sin_port);
}

DTrackSource::~DTrackSource() {
  stop();
  if (fd_ >= 0) ::close(fd_);
}

std::string DTrackSource::name() const {
  return "dtrack udp " + config_.address + ":" + std::to_string(bound_port_ ? bound_port_ : config_.port);
}

std::chrono::nanoseconds DTrackSource::estimated_device_latency() const {
  return std::chrono::nanoseconds{latency_ns_.load()};
}

DTrackStats DTrackSource::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

void DTrackSource::reject(std::string message) {
  counters_.malformed.fetch_add(1);
  std::lock_guard lock(stats_mutex_);
  stats_.last_error = std::move(message);
}

void DTrackSource::count_frame(const dtrack::Frame& frame) {
  std::lock_guard lock(stats_mutex_);
  ++stats_.frames;
  stats_.skipped_lines += frame.skipped_lines;
  if (stats_.last_frame) {
    const std::uint32_t last = *stats_.last_frame;
    if (frame.frame > last) {
      stats_.frames_missing += frame.frame - last - 1;
    } else {
      ++stats_.counter_restarts;  // a repeat, a restart of DTrack, or a datagram that overtook another
    }
  }
  stats_.last_frame = frame.frame;
}

double DTrackSource::frame_time_s(const dtrack::Frame& frame, std::chrono::steady_clock::time_point received) {
  if (!frame.time_of_day_s) return seconds_since_start(received);
  const double t = *frame.time_of_day_s;
  // Midnight UTC: the time of day falls by (nearly) a day. Half a day tells a wrap from a late datagram,
  // and a datagram from before the last midnight that arrives after it keeps its own day.
  if (last_time_of_day_s_) {
    if (t < *last_time_of_day_s_ - dtrack::kSecondsPerDay / 2) {
      day_offset_s_ += dtrack::kSecondsPerDay;
    } else if (t > *last_time_of_day_s_ + dtrack::kSecondsPerDay / 2) {
      return day_offset_s_ - dtrack::kSecondsPerDay + t;
    }
  }
  last_time_of_day_s_ = t;
  return day_offset_s_ + t;
}

void DTrackSource::use_frame(const dtrack::Frame& frame, std::chrono::steady_clock::time_point received) {
  if (frame.latency_us) latency_ns_.store(static_cast<std::int64_t>(*frame.latency_us) * 1000);
  DTrackFrameSamples samples = samples_from_dtrack_frame(frame, config_);
  if (!samples.error.empty()) reject("frame " + std::to_string(frame.frame) + ": " + samples.error);
  {
    std::lock_guard lock(stats_mutex_);
    if (!samples.stylus) ++stats_.stylus_not_tracked;
    if (config_.object_body_id && !samples.object) ++stats_.object_not_tracked;
  }
  const double t_s = frame_time_s(frame, received);
  // The object's sample first: the stylus of this frame is then re-expressed against the object as measured
  // in the same frame (object_reference.h takes the newest reference sample).
  for (auto* s : {&samples.object, &samples.stylus}) {
    if (!*s) continue;
    (*s)->t_s = t_s;
    (*s)->received = received;
    publish(**s);
  }
}

void DTrackSource::run(std::stop_token stop) {
  using Clock = std::chrono::steady_clock;
  const std::string listening = "listening on " + name();
  set_status(SourceStatus::running, listening);
  // One byte more than the largest frame, so that an oversized datagram shows as such (MSG_TRUNC).
  std::vector<char> buffer(dtrack::kMaxDatagramBytes + 1);
  auto last_frame_at = Clock::now();
  bool stalled = false;
  while (!stop.stop_requested()) {
    pollfd pfd{fd_, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, 50);
    if (ready < 0 && errno != EINTR) {
      set_status(SourceStatus::failed, std::string("poll failed: ") + std::strerror(errno));
      return;
    }
    std::optional<dtrack::Frame> newest;
    Clock::time_point newest_received{};
    while (ready > 0) {
      const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_TRUNC);
      if (n < 0) {
        if (errno == EINTR) continue;
        break;  // EAGAIN: nothing more waiting
      }
      const auto received = Clock::now();
      const auto size = static_cast<std::size_t>(n);
      if (size > dtrack::kMaxDatagramBytes) {
        reject("a datagram of " + std::to_string(size) + " bytes, more than a DTrack frame's " +
               std::to_string(dtrack::kMaxDatagramBytes));
        continue;
      }
      dtrack::DecodeResult result = dtrack::decode_frame(std::string_view(buffer.data(), size));
      if (!result.ok()) {
        reject(std::move(result.error.message));
        continue;
      }
      count_frame(*result.frame);
      if (newest) {
        std::lock_guard lock(stats_mutex_);
        ++stats_.frames_superseded;
      }
      newest = std::move(result.frame);
      newest_received = received;
    }
    const auto now = Clock::now();
    if (newest) {
      last_frame_at = newest_received;
      if (stalled) {
        stalled = false;
        counters_.resyncs.fetch_add(1);
        set_status(SourceStatus::running, listening);
      }
      use_frame(*newest, newest_received);
    } else if (!stalled && now - last_frame_at > config_.silence_timeout) {
      stalled = true;
      set_status(SourceStatus::stalled, "no DTrack frame for " + std::to_string(config_.silence_timeout.count()) +
                                            " ms on " + name() + " (is DTrack's output sent to this host and port?)");
    }
  }
}

}  // namespace scanpaint::tracking
