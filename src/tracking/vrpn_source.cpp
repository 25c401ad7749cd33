#include "tracking/vrpn_source.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>

#include "core/errors.h"

namespace scanpaint::tracking {
namespace vrpn_client {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr milliseconds kPollSlice{50};
constexpr milliseconds kPingInterval{1000};
constexpr milliseconds kLobInterval{2000};

std::string errno_text(int error) { return error ? std::strerror(error) : "end of stream"; }

// Closes a descriptor when it goes out of scope unless released.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

bool valid_host_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '_';
}

// Writes everything or gives up (false) on an error or a full socket; the messages are small.
bool send_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

}  // namespace vrpn_client

using vrpn_client::Clock;
using vrpn_client::Fd;

std::string VrpnDevice::to_string() const {
  return sender + "@" + (direct_tcp ? "tcp://" : "") + host + ":" + std::to_string(port);
}

VrpnDevice parse_vrpn_device(std::string_view text) {
  const std::string quoted = "vrpn: '" + std::string(text.substr(0, 200)) + "'";
  const std::size_t at = text.find('@');
  if (at == std::string_view::npos) {
    throw InvalidInput(quoted + " is not a VRPN device name: expected Sender@host[:port] (e.g. Tracker0@localhost)");
  }
  VrpnDevice d;
  d.sender = std::string(text.substr(0, at));
  if (d.sender.empty()) throw InvalidInput(quoted + ": no device (sender) name before '@' (e.g. Tracker0@localhost)");
  if (d.sender.size() > 95) throw InvalidInput(quoted + ": the device name is longer than VRPN's 95 characters");
  for (char c : d.sender) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) {
      throw InvalidInput(quoted + ": the device name holds a control character");
    }
  }
  std::string_view location = text.substr(at + 1);
  if (location.find('@') != std::string_view::npos) throw InvalidInput(quoted + ": more than one '@'");
  if (location.starts_with("tcp://")) {
    d.direct_tcp = true;
    location.remove_prefix(6);
  } else if (location.starts_with("x-vrpn://")) {
    location.remove_prefix(9);
  } else if (location.starts_with("tcp:")) {
    d.direct_tcp = true;
    location.remove_prefix(4);
  } else if (const std::size_t scheme = location.find("://"); scheme != std::string_view::npos) {
    throw InvalidInput(quoted + ": unknown scheme '" + std::string(location.substr(0, scheme)) +
                       "://' (VRPN names use tcp://, tcp: or x-vrpn://, or none)");
  }
  const std::size_t colon = location.rfind(':');
  std::string_view host = location.substr(0, colon);
  if (colon != std::string_view::npos) {
    const std::string_view port = location.substr(colon + 1);
    unsigned value = 0;
    const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (port.empty() || ec != std::errc() || ptr != port.data() + port.size() || value < 1 || value > 65535) {
      throw InvalidInput(quoted + ": the port '" + std::string(port) + "' is not a number in 1..65535");
    }
    d.port = static_cast<std::uint16_t>(value);
  }
  if (host.empty()) throw InvalidInput(quoted + ": no host after '@' (e.g. Tracker0@localhost)");
  if (host.find(':') != std::string_view::npos) {
    throw InvalidInput(quoted + ": '" + std::string(host) + "' is not a host name or IPv4 address (IPv6 is not supported)");
  }
  for (char c : host) {
    if (!vrpn_client::valid_host_char(c)) {
      throw InvalidInput(quoted + ": the host '" + std::string(host) + "' holds '" + std::string(1, c) +
                         "' (a host name or IPv4 address is expected)");
    }
  }
  d.host = std::string(host);
  return d;
}

void validate_vrpn_config(const VrpnConfig& c) {
  const VrpnDevice tracker = parse_vrpn_device(c.tracker);
  auto sensor_ok = [](int s) { return s >= 0 && s <= 65535; };
  if (!sensor_ok(c.stylus_sensor)) {
    throw InvalidInput("vrpn: the stylus sensor " + std::to_string(c.stylus_sensor) + " is not 0..65535");
  }
  if (c.object_sensor) {
    if (!sensor_ok(*c.object_sensor)) {
      throw InvalidInput("vrpn: the object sensor " + std::to_string(*c.object_sensor) + " is not 0..65535");
    }
    if (*c.object_sensor == c.stylus_sensor) {
      throw InvalidInput("vrpn: the object sensor and the stylus sensor are both " + std::to_string(c.stylus_sensor));
    }
  }
  if (c.button) {
    if (c.button->find('@') != std::string::npos) {
      const VrpnDevice button = parse_vrpn_device(*c.button);
      if (button.host != tracker.host || button.port != tracker.port) {
        throw InvalidInput("vrpn: the button device " + button.to_string() + " is not on the tracker's server " +
                           tracker.host + ":" + std::to_string(tracker.port) +
                           " (one connection carries both; run both devices in one vrpn_server)");
      }
    } else if (c.button->empty() || c.button->size() > 95) {
      throw InvalidInput("vrpn: the button device name must be 1..95 characters");
    }
  }
  if (c.paint_button < 0 || c.paint_button >= static_cast<int>(vrpn::kMaxButtons)) {
    throw InvalidInput("vrpn: the paint button " + std::to_string(c.paint_button) + " is not 0..255");
  }
  for (auto [value, what] : {std::pair{c.connect_timeout, "connect timeout"}, {c.reconnect_initial, "reconnect back-off"},
                             {c.silence_timeout, "silence timeout"}, {c.dead_timeout, "dead-link timeout"}}) {
    if (value.count() <= 0) throw InvalidInput(std::string("vrpn: the ") + what + " must be positive");
  }
  if (c.reconnect_max < c.reconnect_initial) throw InvalidInput("vrpn: reconnect back-off must have initial <= max");
  if (c.queue_capacity == 0) throw InvalidInput("vrpn: the queue capacity must be at least 1");
}

VrpnSource::VrpnSource(VrpnConfig config) : PoseSource(config.queue_capacity), config_(std::move(config)) {
  validate_vrpn_config(config_);
  tracker_ = parse_vrpn_device(config_.tracker);
  if (config_.button) {
    button_sender_ = config_.button->find('@') == std::string::npos ? *config_.button : parse_vrpn_device(*config_.button).sender;
  }
}

VrpnSource::~VrpnSource() { stop(); }

std::optional<VrpnClockAnchor> VrpnSource::clock_anchor() const {
  std::lock_guard lock(mutex_);
  return anchor_;
}

vrpn::DecoderCounters VrpnSource::decoder_counters() const {
  std::lock_guard lock(mutex_);
  return decoder_counters_;
}

void VrpnSource::sync_counters() {
  // The decoder's counters are cumulative over connections (reset() keeps them).
  const vrpn::DecoderCounters c = decoder_.counters();
  {
    std::lock_guard lock(mutex_);
    decoder_counters_ = c;
  }
  counters_.bytes_discarded.store(c.bytes_discarded);
  counters_.resyncs.store(c.resyncs);
  counters_.malformed.store(c.malformed + c.undescribed);
}

VrpnSource::Outcome VrpnSource::open(std::stop_token stop, int& fd_out, std::string& message) {
  const std::string where = tracker_.host + ":" + std::to_string(tracker_.port);
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int gai = ::getaddrinfo(tracker_.host.c_str(), nullptr, &hints, &found);
  if (gai != 0 || !found) {
    message = "cannot resolve '" + tracker_.host + "': " + ::gai_strerror(gai);
    return Outcome::disconnected;
  }
  sockaddr_in server = *reinterpret_cast<const sockaddr_in*>(found->ai_addr);
  ::freeaddrinfo(found);
  server.sin_port = htons(tracker_.port);
  const auto deadline = Clock::now() + config_.connect_timeout;

  if (tracker_.direct_tcp) {
    Fd fd(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (fd.get() < 0) {
      message = std::string("cannot create a TCP socket: ") + std::strerror(errno);
      return Outcome::disconnected;
    }
    if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&server), sizeof server) != 0 && errno != EINPROGRESS) {
      message = "cannot connect to " + where + ": " + std::strerror(errno);
      return Outcome::disconnected;
    }
    while (true) {
      if (stop.stop_requested()) return Outcome::stopped;
      pollfd pfd{fd.get(), POLLOUT, 0};
      const int ready = ::poll(&pfd, 1, static_cast<int>(vrpn_client::kPollSlice.count()));
      if (ready > 0) break;
      if (Clock::now() > deadline) {
        message = "no answer from " + where + " within " + std::to_string(config_.connect_timeout.count()) + " ms";
        return Outcome::disconnected;
      }
    }
    int error = 0;
    socklen_t len = sizeof error;
    ::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &error, &len);
    if (error != 0) {
      message = "cannot connect to " + where + ": " + std::strerror(error);
      return Outcome::disconnected;
    }
    fd_out = fd.release();
    return Outcome::ok;
  }

  // The UDP lob: the server connects back to a port we listen on, at the address that routes to it.
  Fd udp(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (udp.get() < 0 || ::connect(udp.get(), reinterpret_cast<const sockaddr*>(&server), sizeof server) != 0) {
    message = "cannot reach " + where + " by UDP: " + std::strerror(errno);
    return Outcome::disconnected;
  }
  sockaddr_in local{};
  socklen_t local_len = sizeof local;
  ::getsockname(udp.get(), reinterpret_cast<sockaddr*>(&local), &local_len);
  local.sin_port = 0;
  Fd listener(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (listener.get() < 0 || ::bind(listener.get(), reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0 ||
      ::listen(listener.get(), 1) != 0) {
    message = std::string("cannot listen for the server's call back: ") + std::strerror(errno);
    return Outcome::disconnected;
  }
  local_len = sizeof local;
  ::getsockname(listener.get(), reinterpret_cast<sockaddr*>(&local), &local_len);
  char ip[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &local.sin_addr, ip, sizeof ip);
  const std::string lob = vrpn::encode_lob(ip, ntohs(local.sin_port));
  auto next_lob = Clock::now();
  while (true) {
    if (stop.stop_requested()) return Outcome::stopped;
    const auto now = Clock::now();
    if (now >= next_lob) {
      // A refused datagram (no server yet) shows up as an error on a later send: ignored, we keep asking.
      (void)::send(udp.get(), lob.data(), lob.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      next_lob = now + vrpn_client::kLobInterval;
    }
    if (now > deadline) {
      message = "no call back from " + where + " within " + std::to_string(config_.connect_timeout.count()) +
                " ms (is a VRPN server there? a tcp:// name connects to it directly)";
      return Outcome::disconnected;
    }
    pollfd pfd{listener.get(), POLLIN, 0};
    if (::poll(&pfd, 1, static_cast<int>(vrpn_client::kPollSlice.count())) <= 0) continue;
    const int fd = ::accept4(listener.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd >= 0) {
      fd_out = fd;
      return Outcome::ok;
    }
  }
}

void VrpnSource::handle(const vrpn::Event& e, Clock::time_point received) {
  using Kind = vrpn::Event::Kind;
  if (e.kind == Kind::pos_quat) {
    if (e.sender != tracker_.sender) return;
    int station = 0;
    if (e.pose.sensor == config_.stylus_sensor) {
      station = 1;
    } else if (config_.object_sensor && e.pose.sensor == *config_.object_sensor) {
      station = 2;
    } else {
      ignored_reports_.fetch_add(1);
      return;
    }
    const std::int64_t server_us = e.time.total_microseconds();
    VrpnClockAnchor anchor;
    {
      std::lock_guard lock(mutex_);
      if (!anchor_) anchor_ = VrpnClockAnchor{server_us, seconds_since_start(received)};
      anchor = *anchor_;
    }
    PoseSample s;
    s.t_s = anchor.first_t_s + static_cast<double>(server_us - anchor.first_server_us) * 1e-6;
    s.station = station;
    s.position = e.pose.position;
    s.orientation = e.pose.orientation;
    s.pressed = station == 1 && pressed_;
    s.received = received;
    publish(s);
    last_report_ = received;
    return;
  }
  if (button_sender_.empty() || e.sender != button_sender_) return;
  if (e.kind == Kind::button_change && e.button.button == config_.paint_button) {
    pressed_ = e.button.pressed;
  } else if (e.kind == Kind::button_states && static_cast<std::size_t>(config_.paint_button) < e.states.size()) {
    pressed_ = e.states[static_cast<std::size_t>(config_.paint_button)];
  }
}

VrpnSource::Outcome VrpnSource::stream(int fd, std::stop_token stop, std::string& message, bool& handshake_done) {
  using vrpn_client::kPingInterval;
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  const std::string where = tracker_.host + ":" + std::to_string(tracker_.port);
  if (!vrpn_client::send_all(fd, vrpn::encode_cookie())) {
    message = "cannot write to " + where + ": " + vrpn_client::errno_text(errno);
    return Outcome::disconnected;
  }
  // Our own numbering: sender 0 the tracker, 1 the button device (when another sender), type 0 the ping.
  std::vector<std::string> senders{tracker_.sender};
  if (!button_sender_.empty() && button_sender_ != tracker_.sender) senders.push_back(button_sender_);
  std::vector<Clock::time_point> ping_due(senders.size());
  std::vector<bool> awaiting_pong(senders.size(), true);
  auto send_ping = [&](std::size_t i) {
    std::string out;
    vrpn::encode_message(out, vrpn::now(), static_cast<std::int32_t>(i), 0, {});
    ping_due[i] = Clock::now() + kPingInterval;
    return vrpn_client::send_all(fd, out);
  };

  handshake_done = false;
  auto last_bytes = Clock::now();
  const auto handshake_deadline = last_bytes + config_.connect_timeout;
  std::vector<vrpn::Event> events;
  char buffer[16384];
  while (!stop.stop_requested()) {
    pollfd pfd{fd, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(vrpn_client::kPollSlice.count()));
    if (ready < 0 && errno != EINTR) {
      message = std::string("poll failed: ") + std::strerror(errno);
      return Outcome::disconnected;
    }
    auto now = Clock::now();
    if (ready > 0) {
      const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
        message = "connection to " + where + " lost: " + vrpn_client::errno_text(n == 0 ? 0 : errno);
        return Outcome::disconnected;
      }
      if (n > 0) {
        now = Clock::now();
        last_bytes = now;
        events.clear();
        decoder_.feed(std::string_view(buffer, static_cast<std::size_t>(n)), events);
        if (decoder_.error()) {
          message = where + ": " + *decoder_.error();
          return Outcome::failed;
        }
        if (!handshake_done && decoder_.cookie_seen()) {
          handshake_done = true;
          std::string out;
          const vrpn::TimeValue t = vrpn::now();
          for (std::size_t i = 0; i < senders.size(); ++i) {
            vrpn::encode_description(out, vrpn::system_type::sender_description, static_cast<std::int32_t>(i), senders[i], t);
          }
          vrpn::encode_description(out, vrpn::system_type::type_description, 0, vrpn::type_name::ping, t);
          if (!vrpn_client::send_all(fd, out)) {
            message = "cannot write to " + where + ": " + vrpn_client::errno_text(errno);
            return Outcome::disconnected;
          }
          for (std::size_t i = 0; i < senders.size(); ++i) send_ping(i);
          last_report_ = now;
          if (counters_.disconnects.load() > 0) counters_.reconnects.fetch_add(1);
          std::string status = "connected to " + tracker_.to_string();
          if (!decoder_.warning().empty()) status += " (" + decoder_.warning() + ")";
          set_status(SourceStatus::running, status);
        }
        for (const vrpn::Event& e : events) {
          if (e.kind == vrpn::Event::Kind::pong) {
            pongs_.fetch_add(1);
            for (std::size_t i = 0; i < senders.size(); ++i) {
              if (senders[i] == e.sender) awaiting_pong[i] = false;
            }
            continue;
          }
          const bool was_stalled = e.kind == vrpn::Event::Kind::pos_quat && status() == SourceStatus::stalled;
          const std::uint64_t before = counters_.samples.load();
          handle(e, now);
          if (was_stalled && counters_.samples.load() != before) {
            set_status(SourceStatus::running, "connected to " + tracker_.to_string());
          }
        }
        sync_counters();
      }
    }
    if (!handshake_done) {
      if (now > handshake_deadline) {
        message = "no VRPN greeting from " + where + " within " + std::to_string(config_.connect_timeout.count()) + " ms";
        return Outcome::disconnected;
      }
      continue;
    }
    // Pings: until each device's pong, and whenever the link has been quiet for a second (a keep-alive that
    // tells a silent tracker from a dead link).
    for (std::size_t i = 0; i < senders.size(); ++i) {
      const bool quiet = now - last_bytes > kPingInterval;
      if ((awaiting_pong[i] || quiet) && now >= ping_due[i]) {
        if (quiet) awaiting_pong[i] = true;
        if (!send_ping(i)) {
          message = "cannot write to " + where + ": " + vrpn_client::errno_text(errno);
          return Outcome::disconnected;
        }
      }
    }
    if (now - last_bytes > config_.dead_timeout) {
      message = "nothing from " + where + " for " + std::to_string(config_.dead_timeout.count()) +
                " ms (pings unanswered); reconnecting";
      return Outcome::disconnected;
    }
    if (status() == SourceStatus::running && now - last_report_ > config_.silence_timeout) {
      set_status(SourceStatus::stalled, "no report from " + tracker_.sender + " for " +
                                            std::to_string(config_.silence_timeout.count()) + " ms");
    }
  }
  return Outcome::stopped;
}

void VrpnSource::run(std::stop_token stop) {
  auto backoff = config_.reconnect_initial;
  while (!stop.stop_requested()) {
    set_status(SourceStatus::connecting, "connecting to " + tracker_.to_string());
    int raw_fd = -1;
    std::string message;
    Outcome o = open(stop, raw_fd, message);
    if (o == Outcome::ok) {
      Fd fd(raw_fd);
      bool was_up = false;
      o = stream(fd.get(), stop, message, was_up);
      decoder_.finish();
      sync_counters();
      decoder_.reset();
      pressed_ = false;
      if (was_up && o == Outcome::disconnected) {
        counters_.disconnects.fetch_add(1);
        backoff = config_.reconnect_initial;
      }
    }
    if (o == Outcome::stopped) break;
    if (o == Outcome::failed) {
      set_status(SourceStatus::failed, message);
      return;
    }
    set_status(SourceStatus::disconnected, message);
    if (!sleep_for(stop, backoff)) break;
    backoff = std::min(backoff * 2, config_.reconnect_max);
  }
}

}  // namespace scanpaint::tracking
