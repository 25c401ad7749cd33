#include "tracking/dtrack_emulator.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/errors.h"
#include "core/units.h"

namespace scanpaint::tracking {
namespace dtrack_emulator_detail {

using Clock = std::chrono::steady_clock;

std::int64_t to_ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

double fault_number(std::string_view text, std::string_view entry) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    throw InvalidInput("dtrack faults: '" + std::string(entry) + "': '" + std::string(text) + "' is not a number");
  }
  return v;
}

// "T" or "T:D" into at and for (D stays as it was when not given).
void time_window(std::string_view value, std::string_view entry, std::optional<double>& at, double& for_s) {
  const std::size_t colon = value.find(':');
  at = fault_number(value.substr(0, colon), entry);
  if (colon != std::string_view::npos) for_s = fault_number(value.substr(colon + 1), entry);
  if (*at < 0 || !(for_s > 0)) {
    throw InvalidInput("dtrack faults: '" + std::string(entry) + "': T[:D] needs T >= 0 and D > 0");
  }
}

bool within(const std::optional<double>& at, double for_s, double t) { return at && t >= *at && t < *at + for_s; }

// Rotation matrices of the noise: a random small turn applied in the room frame.
Eigen::Quaterniond jitter(std::mt19937_64& rng, double noise_deg) {
  if (noise_deg <= 0) return Eigen::Quaterniond::Identity();
  std::normal_distribution<double> g(0.0, noise_deg * kRadiansPerDegree);
  const Eigen::Vector3d spin(g(rng), g(rng), g(rng));
  if (spin.norm() == 0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(spin.norm(), spin.normalized()));
}

}  // namespace dtrack_emulator_detail

DTrackFaultPlan parse_dtrack_fault_plan(std::string_view text) {
  using namespace dtrack_emulator_detail;
  DTrackFaultPlan plan;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view entry = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    start = comma == std::string_view::npos ? text.size() + 1 : comma + 1;
    if (entry.empty()) continue;
    const std::size_t eq = entry.find('=');
    if (eq == std::string_view::npos) throw InvalidInput("dtrack faults: '" + std::string(entry) + "' is not key=value");
    const std::string_view key = entry.substr(0, eq);
    const std::string_view value = entry.substr(eq + 1);
    auto probability = [&]() {
      const double p = fault_number(value, entry);
      if (p < 0 || p > 1) throw InvalidInput("dtrack faults: '" + std::string(entry) + "': a probability must be in [0, 1]");
      return p;
    };
    if (key == "garbage") {
      plan.garbage_probability = probability();
    } else if (key == "truncate") {
      plan.truncate_probability = probability();
    } else if (key == "lose") {
      time_window(value, entry, plan.lose_stylus_at_s, plan.lose_stylus_for_s);
    } else if (key == "lose-object") {
      time_window(value, entry, plan.lose_object_at_s, plan.lose_object_for_s);
    } else if (key == "pause") {
      time_window(value, entry, plan.pause_at_s, plan.pause_for_s);
    } else {
      throw InvalidInput("dtrack faults: unknown fault '" + std::string(key) + "' (garbage, truncate, lose, lose-object, pause)");
    }
  }
  return plan;
}

float dtrack_emulated_force(double script_t_s, bool pressed) {
  if (!pressed) return 0.0f;
  return static_cast<float>(0.55 + 0.35 * std::sin(2 * std::numbers::pi * 0.5 * script_t_s));
}

DTrackEmulator::DTrackEmulator(std::shared_ptr<const VirtualWorld> world, DTrackEmulatorConfig config)
    : world_(std::move(world)), config_(std::move(config)), rng_(config_.seed) {
  if (!world_) throw InvalidInput("dtrack emulator: no world");
  if (!(config_.rate_hz > 0 && config_.rate_hz <= 1000)) throw InvalidInput("dtrack emulator: the rate must be in (0, 1000] Hz");
  if (!(config_.noise_mm >= 0) || !(config_.noise_deg >= 0)) throw InvalidInput("dtrack emulator: noise must be 0 or more");
  for (double p : {config_.faults.garbage_probability, config_.faults.truncate_probability}) {
    if (!(p >= 0 && p <= 1)) throw InvalidInput("dtrack emulator: a fault probability must be in [0, 1]");
  }
  if (config_.stylus_id < 0 || (config_.object_body_id && *config_.object_body_id < 0)) {
    throw InvalidInput("dtrack emulator: body ids are 0 or more");
  }
  if (config_.stylus_kind == DTrackStylusKind::body && config_.object_body_id && *config_.object_body_id == config_.stylus_id) {
    throw InvalidInput("dtrack emulator: the stylus and the object cannot be the same body");
  }
  if (config_.stylus_kind == DTrackStylusKind::flystick && config_.stylus_id >= 64) {
    throw InvalidInput("dtrack emulator: a Flystick id below 64, please (every Flystick up to it is listed)");
  }
  if (config_.paint_button < 0 || config_.paint_button >= dtrack::kOldFlystickButtons) {
    throw InvalidInput("dtrack emulator: the paint button must be 0..7");
  }
  if (!config_.stylus_tip_offset_mm.allFinite()) throw InvalidInput("dtrack emulator: the tip offset is not finite");
  if (config_.start_time_of_day_s && !(*config_.start_time_of_day_s >= 0 && *config_.start_time_of_day_s < dtrack::kSecondsPerDay)) {
    throw InvalidInput("dtrack emulator: the start time of day must be in [0, 86400) s");
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (::getaddrinfo(config_.host.c_str(), nullptr, &hints, &found) != 0 || !found) {
    throw InvalidInput("dtrack emulator: '" + config_.host + "' is not an IPv4 address or a known host");
  }
  address_ = reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr.s_addr;
  ::freeaddrinfo(found);
}

DTrackEmulator::~DTrackEmulator() { stop(); }

void DTrackEmulator::set_emission_callback(std::function<void(const DTrackEmission&)> callback) {
  if (thread_.joinable()) throw InvalidInput("dtrack emulator: set the emission callback before start()");
  callback_ = std::move(callback);
}

void DTrackEmulator::start() {
  if (thread_.joinable()) throw InvalidInput("dtrack emulator: already started");
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw IoError("dtrack emulator", std::string("cannot create a UDP socket: ") + std::strerror(errno));
  // Frame 0's time, in microseconds since the Unix epoch: the configured time of day on a fixed day
  // (14 November 2023), or the host's clock.
  if (config_.start_time_of_day_s) {
    start_epoch_us_ = (std::int64_t{1699920000} * 1000000) + std::llround(*config_.start_time_of_day_s * 1e6);
  } else {
    start_epoch_us_ =
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  }
  start_ns_.store(dtrack_emulator_detail::to_ns(dtrack_emulator_detail::Clock::now()));
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

void DTrackEmulator::stop() noexcept {
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
    thread_ = {};
  }
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

DTrackEmulatorStats DTrackEmulator::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

double DTrackEmulator::script_time_s() const {
  const std::int64_t start = start_ns_.load();
  if (start < 0) return -1.0;
  return static_cast<double>(dtrack_emulator_detail::to_ns(dtrack_emulator_detail::Clock::now()) - start) * 1e-9;
}

void DTrackEmulator::run(std::stop_token stop) {
  using dtrack_emulator_detail::Clock;
  const Clock::time_point start{std::chrono::nanoseconds(start_ns_.load())};
  const double period_s = 1.0 / config_.rate_hz;
  std::uint64_t k = 0;
  while (!stop.stop_requested()) {
    const Clock::time_point due = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(static_cast<double>(k) * period_s));
    const Clock::time_point now = Clock::now();
    if (now < due) {
      // Short sleeps, so that stop() is quick.
      std::this_thread::sleep_for(std::min<Clock::duration>(due - now, std::chrono::milliseconds(5)));
      continue;
    }
    // Behind by more than a frame (a loaded host): skip to the current frame, as DTrack's counter would.
    const auto current = static_cast<std::uint64_t>(std::chrono::duration<double>(now - start).count() / period_s);
    if (current > k + 1) {
      std::lock_guard lock(mutex_);
      stats_.frames_skipped += current - k;
      k = current;
    }
    try {
      send_frame(k, now);
    } catch (const std::exception&) {
      // A frame the encoder refuses (a world position beyond the printable range) is not sent.
      std::lock_guard lock(mutex_);
      ++stats_.send_errors;
    }
    ++k;
  }
}

void DTrackEmulator::send_bytes(std::string_view bytes) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(config_.port);
  to.sin_addr.s_addr = address_;
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  if (n != static_cast<ssize_t>(bytes.size())) {
    std::lock_guard lock(mutex_);
    ++stats_.send_errors;  // nobody listening (ECONNREFUSED after an ICMP reply), a full buffer
  }
}

void DTrackEmulator::send_frame(std::uint64_t k, std::chrono::steady_clock::time_point now) {
  using namespace dtrack_emulator_detail;
  const DTrackFaultPlan& faults = config_.faults;
  const double t = static_cast<double>(k) / config_.rate_hz;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);

  DTrackEmission e;
  e.script_t_s = t;
  e.frame = static_cast<std::uint32_t>(config_.first_frame + k);  // wraps as a 32-bit counter does
  const std::int64_t epoch_us = start_epoch_us_ + std::llround(static_cast<double>(k) * 1e6 / config_.rate_hz);
  const std::int64_t epoch_s = epoch_us / 1000000;
  const auto micro = static_cast<std::uint32_t>(epoch_us % 1000000);
  e.time_of_day_s = static_cast<double>(epoch_s % 86400) + static_cast<double>(micro) * 1e-6;

  const HandState hand = world_->hand(t);
  const RigidPose object = world_->object_sensor(t);
  e.stylus_tip_mm = hand.tip * kMmPerInch;
  e.stylus_orientation = hand.orientation;
  e.pressed = hand.pressed;
  e.force = dtrack_emulated_force(t, hand.pressed);
  e.object_mm = object.position * kMmPerInch;
  e.object_orientation = object.orientation;
  e.stylus_tracked = !within(faults.lose_stylus_at_s, faults.lose_stylus_for_s, t);
  e.object_tracked = config_.object_body_id && !within(faults.lose_object_at_s, faults.lose_object_for_s, t);

  // The measurement, with noise: the stylus body's origin is the tip minus the offset.
  const Eigen::Quaterniond stylus_rotation = (jitter(rng_, config_.noise_deg) * hand.orientation).normalized();
  const Eigen::Vector3d stylus_mm = e.stylus_tip_mm - stylus_rotation * config_.stylus_tip_offset_mm +
                                    config_.noise_mm * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  const Eigen::Quaterniond object_rotation = (jitter(rng_, config_.noise_deg) * object.orientation).normalized();
  const Eigen::Vector3d object_mm = e.object_mm + config_.noise_mm * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));

  dtrack::Frame f;
  f.frame = e.frame;
  f.time_of_day_s = e.time_of_day_s;
  f.epoch_s = epoch_s;
  f.epoch_us = micro;
  f.latency_us = config_.latency_us;
  const bool flystick = config_.stylus_kind == DTrackStylusKind::flystick;
  // Bodies in id order; only tracked ones are listed.
  std::vector<dtrack::Body> bodies;
  if (!flystick && e.stylus_tracked) bodies.push_back({config_.stylus_id, 0.95, stylus_mm, stylus_rotation.toRotationMatrix()});
  if (e.object_tracked) bodies.push_back({*config_.object_body_id, 0.9, object_mm, object_rotation.toRotationMatrix()});
  int spare_id = 0;
  if (config_.extra_lines) {
    // A body with no role, somewhere in the room, that the receiver must leave alone.
    for (const auto& b : bodies) spare_id = std::max(spare_id, b.id + 1);
    if (!flystick) spare_id = std::max(spare_id, config_.stylus_id + 1);
    if (config_.object_body_id) spare_id = std::max(spare_id, *config_.object_body_id + 1);
    bodies.push_back({spare_id, 0.5, Eigen::Vector3d(-500, 250, 1000),
                      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix()});
    f.calibrated_bodies = static_cast<std::uint32_t>(spare_id + 1);
  }
  std::sort(bodies.begin(), bodies.end(), [](const dtrack::Body& a, const dtrack::Body& b) { return a.id < b.id; });
  f.bodies = std::move(bodies);
  if (flystick) {
    f.flystick_format = config_.flystick_format;
    const bool old_format = config_.flystick_format == dtrack::FlystickFormat::old_6df;
    for (int id = 0; id <= config_.stylus_id; ++id) {
      dtrack::Flystick s;
      s.id = id;
      // A Flystick2 has 6 buttons; more when the paint button is beyond them.
      s.button_count = old_format ? dtrack::kOldFlystickButtons : std::max(6, config_.paint_button + 1);
      s.controllers = old_format ? std::vector<double>{} : std::vector<double>{0.0, 0.0};
      s.quality = -1;
      s.position_mm = Eigen::Vector3d::Zero();
      s.rotation = Eigen::Matrix3d::Zero();
      if (id == config_.stylus_id) {
        if (e.stylus_tracked) {
          s.quality = 1.0;
          s.position_mm = stylus_mm;
          s.rotation = stylus_rotation.toRotationMatrix();
        }
        // The buttons stay valid while the radio link is up, tracked or not.
        if (e.pressed) s.buttons = 1u << config_.paint_button;
        if (!old_format) s.controllers[1] = static_cast<double>(e.force);
      }
      f.flysticks.push_back(std::move(s));
    }
  }
  dtrack::EncodeOptions options;
  options.use_ts2 = config_.use_ts2;
  options.line_end = config_.line_end;
  std::string datagram = dtrack::encode_frame(f, options);
  if (config_.extra_lines) {
    // Lines a receiver skips: single markers, and an identifier from a later DTrack.
    datagram += "3d 2 [7 1.000][1.000 2.000 3.000] [9 1.000][4.000 5.000 6.000]" + config_.line_end;
    datagram += "zz9 1 [0 1 2][3 4 5]" + config_.line_end;
  }

  if (within(faults.pause_at_s, faults.pause_for_s, t)) {
    e.paused = true;
    std::lock_guard lock(mutex_);
    ++stats_.frames_paused;
  } else {
    if (u(rng_) < faults.garbage_probability) {
      std::string garbage(1 + static_cast<std::size_t>(u(rng_) * 64), '\0');
      for (char& c : garbage) {
        c = static_cast<char>(static_cast<int>(u(rng_) * 256));
        if (c == 'f') c = 'g';  // never "fr": garbage must never pass for a frame
      }
      send_bytes(garbage);
      e.garbage_before = true;
      std::lock_guard lock(mutex_);
      ++stats_.garbage_sent;
    }
    if (u(rng_) < faults.truncate_probability && datagram.size() > 1) {
      datagram.resize(1 + static_cast<std::size_t>(u(rng_) * static_cast<double>(datagram.size() - 1)));
      e.truncated = true;
    }
    send_bytes(datagram);
    std::lock_guard lock(mutex_);
    ++stats_.frames_sent;
    if (e.truncated) ++stats_.truncated;
  }
  e.datagram = std::move(datagram);
  e.sent = now;
  if (!callback_) return;
  try {
    callback_(e);
  } catch (...) {
    // An observer's failure must not stop the sender.
  }
}

}  // namespace scanpaint::tracking
