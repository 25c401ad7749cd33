#include "tracking/vrpn_emulator.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>

#include "core/errors.h"
#include "core/units.h"

namespace scanpaint::tracking {
namespace vrpn_emulation {

using Clock = std::chrono::steady_clock;
constexpr double kMetresPerInch = 0.0254;
// A client that stops reading loses reports rather than growing the queue without bound.
constexpr std::size_t kMaxPendingBytes = 256 * 1024;

double fault_number(std::string_view text, std::string_view entry) {
  double v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw InvalidInput("vrpn faults: '" + std::string(entry) + "': '" + std::string(text) + "' is not a number");
  }
  return v;
}

std::int64_t to_ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

// Sender and type IDs of this server, in registration order as a vrpn_server would number them.
namespace ids {
constexpr std::int32_t control = 0, tracker = 1, button = 2;
constexpr std::int32_t pos_quat = 4, velocity = 5, ping = 6, pong = 7, text = 8, button_change = 9, button_states = 10;
}  // namespace ids

const std::vector<std::string_view>& type_names() {
  static const std::vector<std::string_view> names{
      "VRPN_Connection_Got_First_Connection", "VRPN_Connection_Got_Connection",
      "VRPN_Connection_Dropped_Connection",   "VRPN_Connection_Dropped_Last_Connection",
      vrpn::type_name::pos_quat,              vrpn::type_name::velocity,
      vrpn::type_name::ping,                  vrpn::type_name::pong,
      vrpn::type_name::text,                  vrpn::type_name::button_change,
      vrpn::type_name::button_states};
  return names;
}

}  // namespace vrpn_emulation

using vrpn_emulation::Clock;

VrpnFaultPlan parse_vrpn_fault_plan(std::string_view text) {
  VrpnFaultPlan plan;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view entry = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    start = comma == std::string_view::npos ? text.size() + 1 : comma + 1;
    if (entry.empty()) continue;
    const std::size_t eq = entry.find('=');
    if (eq == std::string_view::npos) throw InvalidInput("vrpn faults: '" + std::string(entry) + "' is not key=value");
    const std::string_view key = entry.substr(0, eq);
    const std::string_view value = entry.substr(eq + 1);
    auto probability = [&] {
      const double p = vrpn_emulation::fault_number(value, entry);
      if (p < 0 || p > 1) throw InvalidInput("vrpn faults: '" + std::string(entry) + "': a probability must be in [0, 1]");
      return p;
    };
    if (key == "garbage") {
      plan.garbage_probability = probability();
    } else if (key == "truncate") {
      plan.truncate_probability = probability();
    } else if (key == "disconnect") {
      plan.disconnect_at_s = vrpn_emulation::fault_number(value, entry);
      if (*plan.disconnect_at_s < 0) throw InvalidInput("vrpn faults: '" + std::string(entry) + "': disconnect=T needs T >= 0");
    } else if (key == "pause") {
      const std::size_t colon = value.find(':');
      plan.pause_at_s = vrpn_emulation::fault_number(value.substr(0, colon), entry);
      if (colon != std::string_view::npos) plan.pause_for_s = vrpn_emulation::fault_number(value.substr(colon + 1), entry);
      if (*plan.pause_at_s < 0 || !(plan.pause_for_s > 0)) {
        throw InvalidInput("vrpn faults: '" + std::string(entry) + "': pause=T[:D] needs T >= 0 and D > 0");
      }
    } else {
      throw InvalidInput("vrpn faults: unknown fault '" + std::string(key) + "' (garbage, truncate, disconnect, pause)");
    }
  }
  return plan;
}

struct VrpnEmulator::Link {
  int fd = -1;
  bool lob = false;
  bool greeted = false;  // the client's cookie arrived and our descriptions went out
  vrpn::StreamDecoder decoder;
  std::string out;
  int pending_fd = -1;  // a lob call back still connecting
  std::optional<vrpn::Lob> pending_lob;
  Clock::time_point pending_since{};
  bool pressed = false;
  Clock::time_point next_cycle{};
  bool disconnect_done = false;
};

VrpnEmulator::VrpnEmulator(std::shared_ptr<const VirtualWorld> world, VrpnEmulatorConfig config)
    : world_(std::move(world)), config_(std::move(config)), link_(std::make_unique<Link>()), rng_(config_.seed) {
  if (!world_) throw InvalidInput("vrpn emulator: no world");
  if (!(config_.rate_hz > 0 && config_.rate_hz <= 5000)) throw InvalidInput("vrpn emulator: rate must be in (0, 5000] Hz");
  if (!(config_.noise_mm >= 0) || !(config_.noise_deg >= 0) || !std::isfinite(config_.noise_mm) || !std::isfinite(config_.noise_deg)) {
    throw InvalidInput("vrpn emulator: noise must be finite and >= 0");
  }
  for (double p : {config_.faults.garbage_probability, config_.faults.truncate_probability}) {
    if (!(p >= 0 && p <= 1)) throw InvalidInput("vrpn emulator: fault probabilities must be in [0, 1]");
  }
  std::vector<int> sensors{config_.stylus_sensor};
  if (config_.object_sensor) sensors.push_back(*config_.object_sensor);
  sensors.insert(sensors.end(), config_.other_sensors.begin(), config_.other_sensors.end());
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    if (sensors[i] < 0 || sensors[i] > 65535) throw InvalidInput("vrpn emulator: sensor " + std::to_string(sensors[i]) + " is not 0..65535");
    if (std::count(sensors.begin(), sensors.end(), sensors[i]) > 1) {
      throw InvalidInput("vrpn emulator: sensor " + std::to_string(sensors[i]) + " has two roles");
    }
  }
  if (config_.button_count < 1 || config_.button_count > static_cast<int>(vrpn::kMaxButtons) || config_.paint_button < 0 ||
      config_.paint_button >= config_.button_count) {
    throw InvalidInput("vrpn emulator: the paint button must be one of 1..256 buttons");
  }
  // Names are checked by encoding them once.
  std::string probe;
  vrpn::encode_description(probe, vrpn::system_type::sender_description, 0, config_.tracker_name, {});
  if (!config_.button_name.empty()) vrpn::encode_description(probe, vrpn::system_type::sender_description, 0, config_.button_name, {});

  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  if (::inet_pton(AF_INET, config_.address.c_str(), &addr.sin_addr) != 1) {
    throw InvalidInput("vrpn emulator: '" + config_.address + "' is not an IPv4 address");
  }
  const std::string where = config_.address + ":" + std::to_string(config_.port);
  // With port 0 the TCP port is the system's choice and UDP must get the same number: retry if it is taken.
  for (int attempt = 0;; ++attempt) {
    addr.sin_port = htons(config_.port);
    tcp_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    const int one = 1;
    if (tcp_fd_ >= 0) ::setsockopt(tcp_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (tcp_fd_ < 0 || ::bind(tcp_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(tcp_fd_, 4) != 0) {
      const int error = errno;
      if (tcp_fd_ >= 0) ::close(tcp_fd_);
      tcp_fd_ = -1;
      throw IoError(where, std::string("vrpn emulator: cannot listen on TCP: ") + std::strerror(error));
    }
    socklen_t len = sizeof addr;
    ::getsockname(tcp_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    if (!config_.answer_lob) break;
    udp_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (udp_fd_ >= 0) ::setsockopt(udp_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (udp_fd_ >= 0 && ::bind(udp_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) break;
    const int error = errno;
    if (udp_fd_ >= 0) ::close(udp_fd_);
    udp_fd_ = -1;
    ::close(tcp_fd_);
    tcp_fd_ = -1;
    if (config_.port != 0 || attempt >= 20) {
      throw IoError(where, std::string("vrpn emulator: cannot bind UDP: ") + std::strerror(error));
    }
    addr.sin_port = 0;
  }
}

VrpnEmulator::~VrpnEmulator() {
  stop();
  if (tcp_fd_ >= 0) ::close(tcp_fd_);
  if (udp_fd_ >= 0) ::close(udp_fd_);
}

void VrpnEmulator::set_emission_callback(std::function<void(const VrpnEmission&)> callback) {
  if (thread_.joinable()) throw InvalidInput("vrpn emulator: set the emission callback before start()");
  callback_ = std::move(callback);
}

void VrpnEmulator::start() {
  if (thread_.joinable()) throw InvalidInput("vrpn emulator: already started");
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

void VrpnEmulator::stop() noexcept {
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
  drop_client();
  if (link_->pending_fd >= 0) ::close(link_->pending_fd);
  link_->pending_fd = -1;
}

VrpnEmulatorStats VrpnEmulator::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

double VrpnEmulator::script_time_s() const {
  const std::int64_t start = script_start_ns_.load();
  if (start < 0) return -1.0;
  return static_cast<double>(vrpn_emulation::to_ns(Clock::now()) - start) * 1e-9;
}

bool VrpnEmulator::paused(double t) const {
  const VrpnFaultPlan& f = config_.faults;
  return f.pause_at_s && t >= *f.pause_at_s && t < *f.pause_at_s + f.pause_for_s;
}

void VrpnEmulator::drop_client() noexcept {
  Link& l = *link_;
  if (l.fd >= 0) {
    ::shutdown(l.fd, SHUT_RDWR);
    ::close(l.fd);
  }
  l.fd = -1;
  l.greeted = false;
  l.out.clear();
}

void VrpnEmulator::accept_client(int fd, bool lob) {
  drop_client();
  Link& l = *link_;
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  l.fd = fd;
  l.lob = lob;
  l.decoder.reset(true);
  l.out = vrpn::encode_cookie();
}

void VrpnEmulator::send_greeting() {
  Link& l = *link_;
  const vrpn::TimeValue t = vrpn::now();
  namespace ids = vrpn_emulation::ids;
  if (l.lob) vrpn::encode_udp_description(l.out, config_.address, port_, t);
  using vrpn::system_type::sender_description;
  using vrpn::system_type::type_description;
  vrpn::encode_description(l.out, sender_description, ids::control, vrpn::kControlSender, t);
  vrpn::encode_description(l.out, sender_description, ids::tracker, config_.tracker_name, t);
  const bool own_button = !config_.button_name.empty() && config_.button_name != config_.tracker_name;
  if (own_button) vrpn::encode_description(l.out, sender_description, ids::button, config_.button_name, t);
  const auto& types = vrpn_emulation::type_names();
  for (std::size_t i = 0; i < types.size(); ++i) {
    vrpn::encode_description(l.out, type_description, static_cast<std::int32_t>(i), types[i], t);
  }
  std::vector<bool> states(static_cast<std::size_t>(config_.button_count), false);
  states[static_cast<std::size_t>(config_.paint_button)] = l.pressed;
  vrpn::encode_message(l.out, t, own_button ? ids::button : ids::tracker, ids::button_states, vrpn::button_states_payload(states));
  l.greeted = true;
}

void VrpnEmulator::on_client_bytes(std::string_view bytes, Clock::time_point now) {
  Link& l = *link_;
  namespace ids = vrpn_emulation::ids;
  std::vector<vrpn::Event> events;
  l.decoder.feed(bytes, events);
  if (l.decoder.error()) {
    drop_client();
    return;
  }
  if (!l.greeted && l.decoder.cookie_seen()) {
    send_greeting();
    std::int64_t expected = -1;
    script_start_ns_.compare_exchange_strong(expected, vrpn_emulation::to_ns(now));
    l.next_cycle = now;
    std::lock_guard lock(mutex_);
    ++stats_.connections;
  }
  const bool own_button = !config_.button_name.empty() && config_.button_name != config_.tracker_name;
  for (const vrpn::Event& e : events) {
    if (e.kind != vrpn::Event::Kind::ping) continue;
    {
      std::lock_guard lock(mutex_);
      ++stats_.pings;
    }
    std::int32_t sender = -1;
    if (e.sender == config_.tracker_name) sender = ids::tracker;
    if (own_button && e.sender == config_.button_name) sender = ids::button;
    if (sender < 0) continue;  // a device this server does not have
    const vrpn::TimeValue t = vrpn::now();
    vrpn::encode_message(l.out, t, sender, ids::pong, {});
    if (sender == (own_button ? ids::button : ids::tracker)) {
      std::vector<bool> states(static_cast<std::size_t>(config_.button_count), false);
      states[static_cast<std::size_t>(config_.paint_button)] = l.pressed;
      vrpn::encode_message(l.out, t, sender, ids::button_states, vrpn::button_states_payload(states));
    }
  }
}

void VrpnEmulator::emit_cycle(Clock::time_point now) {
  Link& l = *link_;
  namespace ids = vrpn_emulation::ids;
  const double t = script_time_s();
  if (paused(t) || l.out.size() > vrpn_emulation::kMaxPendingBytes) {
    std::lock_guard lock(mutex_);
    ++stats_.cycles_skipped;
    return;
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  if (u(rng_) < config_.faults.garbage_probability) {
    const int n = 1 + static_cast<int>(u(rng_) * 24);
    for (int k = 0; k < n; ++k) l.out += static_cast<char>(static_cast<int>(u(rng_) * 256));
    std::lock_guard lock(mutex_);
    ++stats_.garbage_bursts;
  }
  const vrpn::TimeValue stamp = vrpn::now();
  const HandState hand = world_->hand(t);
  const bool own_button = !config_.button_name.empty() && config_.button_name != config_.tracker_name;
  if (hand.pressed != l.pressed) {
    l.pressed = hand.pressed;
    vrpn::encode_message(l.out, stamp, own_button ? ids::button : ids::tracker, ids::button_change,
                         vrpn::button_change_payload(config_.paint_button, l.pressed));
    std::lock_guard lock(mutex_);
    ++stats_.button_changes;
  }
  struct Report {
    int sensor;
    RigidPose truth;  // metres
  };
  std::vector<Report> reports;
  reports.push_back({config_.stylus_sensor, RigidPose{hand.tip * vrpn_emulation::kMetresPerInch, hand.orientation}});
  if (config_.object_sensor) {
    const RigidPose object = world_->object_sensor(t);
    reports.push_back({*config_.object_sensor, RigidPose{object.position * vrpn_emulation::kMetresPerInch, object.orientation}});
  }
  for (std::size_t k = 0; k < config_.other_sensors.size(); ++k) {
    reports.push_back({config_.other_sensors[k],
                       RigidPose{Eigen::Vector3d(0.1 * static_cast<double>(k + 1), -0.2, 0.05), Eigen::Quaterniond::Identity()}});
  }
  for (const Report& r : reports) {
    VrpnEmission e;
    e.queued = now;
    e.script_t_s = t;
    e.time = stamp;
    e.sensor = r.sensor;
    e.true_position_m = r.truth.position;
    e.true_orientation = r.truth.orientation;
    e.position_m = r.truth.position + config_.noise_mm * 1e-3 * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
    const Eigen::Vector3d spin = config_.noise_deg * kRadiansPerDegree * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
    e.orientation = r.truth.orientation;
    if (spin.norm() > 0) e.orientation = (Eigen::Quaterniond(Eigen::AngleAxisd(spin.norm(), spin.normalized())) * r.truth.orientation).normalized();
    e.pressed = l.pressed;
    vrpn::PosQuat report;
    report.sensor = r.sensor;
    report.position = e.position_m;
    report.orientation = e.orientation;
    std::string message;
    vrpn::encode_message(message, stamp, ids::tracker, ids::pos_quat, vrpn::pos_quat_payload(report));
    if (u(rng_) < config_.faults.truncate_probability) {
      message.resize(1 + static_cast<std::size_t>(u(rng_) * static_cast<double>(message.size() - 1)));
      e.truncated = true;
    }
    e.bytes_sent = message.size();
    l.out += message;
    if (r.sensor == config_.stylus_sensor) {
      // What vrpn_Tracker_NULL sends beside each report: a client must skip the types it does not use.
      vrpn::encode_message(l.out, stamp, ids::tracker, ids::velocity, std::string(72, '\0'));
    }
    {
      std::lock_guard lock(mutex_);
      if (e.truncated) {
        ++stats_.truncated;
      } else {
        ++stats_.reports_sent;
      }
    }
    if (callback_) {
      try {
        callback_(e);
      } catch (...) {
        // An observer's failure must not stop the server.
      }
    }
  }
}

void VrpnEmulator::flush(Clock::time_point) {
  Link& l = *link_;
  if (l.fd < 0 || l.out.empty()) return;
  if (l.greeted && paused(script_time_s())) return;
  while (!l.out.empty()) {
    const ssize_t n = ::send(l.fd, l.out.data(), l.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
    if (n <= 0) {
      drop_client();
      return;
    }
    l.out.erase(0, static_cast<std::size_t>(n));
  }
}

void VrpnEmulator::run(std::stop_token stop) {
  Link& l = *link_;
  char buffer[8192];
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / config_.rate_hz));
  while (!stop.stop_requested()) {
    Clock::time_point now = Clock::now();
    pollfd pfds[4];
    nfds_t n = 0;
    pfds[n++] = {tcp_fd_, POLLIN, 0};
    const nfds_t udp_index = udp_fd_ >= 0 ? n : 99;
    if (udp_fd_ >= 0) pfds[n++] = {udp_fd_, POLLIN, 0};
    const nfds_t client_index = l.fd >= 0 ? n : 99;
    if (l.fd >= 0) pfds[n++] = {l.fd, static_cast<short>(POLLIN | (l.out.empty() ? 0 : POLLOUT)), 0};
    const nfds_t pending_index = l.pending_fd >= 0 ? n : 99;
    if (l.pending_fd >= 0) pfds[n++] = {l.pending_fd, POLLOUT, 0};
    auto wait = std::chrono::nanoseconds(std::chrono::milliseconds(20));
    if (l.greeted) wait = std::clamp<std::chrono::nanoseconds>(l.next_cycle - now, std::chrono::nanoseconds(0), wait);
    const timespec timeout{0, static_cast<long>(wait.count())};
    const int ready = ::ppoll(pfds, n, &timeout, nullptr);
    now = Clock::now();
    if (ready > 0) {
      if (pfds[0].revents & POLLIN) {
        const int fd = ::accept4(tcp_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd >= 0) accept_client(fd, false);
      }
      if (udp_index != 99 && (pfds[udp_index].revents & POLLIN)) {
        const ssize_t got = ::recv(udp_fd_, buffer, sizeof buffer, 0);
        auto lob = got > 0 ? vrpn::decode_lob(std::string_view(buffer, static_cast<std::size_t>(got))) : std::nullopt;
        sockaddr_in back{};
        back.sin_family = AF_INET;
        // A repeated lob of the link being served (the client asks every 2 s until called) is not a new client.
        const bool same = lob && l.pending_lob && l.pending_lob->host == lob->host && l.pending_lob->port == lob->port &&
                          (l.fd >= 0 || l.pending_fd >= 0);
        if (lob && !same && ::inet_pton(AF_INET, lob->host.c_str(), &back.sin_addr) == 1) {
          back.sin_port = htons(lob->port);
          if (l.pending_fd >= 0) ::close(l.pending_fd);
          l.pending_fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
          if (l.pending_fd >= 0 && ::connect(l.pending_fd, reinterpret_cast<const sockaddr*>(&back), sizeof back) != 0 &&
              errno != EINPROGRESS) {
            ::close(l.pending_fd);
            l.pending_fd = -1;
          }
          l.pending_lob = lob;
          l.pending_since = now;
        }
      }
      if (pending_index != 99 && (pfds[pending_index].revents & (POLLOUT | POLLERR | POLLHUP))) {
        int error = 0;
        socklen_t len = sizeof error;
        ::getsockopt(l.pending_fd, SOL_SOCKET, SO_ERROR, &error, &len);
        const int fd = l.pending_fd;
        l.pending_fd = -1;
        if (error == 0) {
          accept_client(fd, true);
          std::lock_guard lock(mutex_);
          ++stats_.lob_callbacks;
        } else {
          ::close(fd);
          l.pending_lob.reset();
        }
      }
      if (client_index != 99 && l.fd >= 0 && (pfds[client_index].revents & (POLLIN | POLLHUP | POLLERR))) {
        const ssize_t got = ::recv(l.fd, buffer, sizeof buffer, 0);
        if (got == 0 || (got < 0 && errno != EAGAIN && errno != EINTR)) {
          drop_client();
        } else if (got > 0) {
          on_client_bytes(std::string_view(buffer, static_cast<std::size_t>(got)), now);
        }
      }
    }
    if (l.pending_fd >= 0 && now - l.pending_since > std::chrono::seconds(2)) {
      ::close(l.pending_fd);
      l.pending_fd = -1;
    }
    const VrpnFaultPlan& f = config_.faults;
    if (l.fd >= 0 && l.greeted && f.disconnect_at_s && !l.disconnect_done && script_time_s() >= *f.disconnect_at_s) {
      l.disconnect_done = true;
      drop_client();
      l.pending_lob.reset();
      std::lock_guard lock(mutex_);
      ++stats_.disconnects;
      continue;
    }
    if (l.fd >= 0 && l.greeted && now >= l.next_cycle) {
      emit_cycle(now);
      l.next_cycle += period;
      if (l.next_cycle <= now) l.next_cycle = now + period;
    }
    flush(now);
  }
}

}  // namespace scanpaint::tracking
