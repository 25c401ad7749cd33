#include "tracking/opentrack_source.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/errors.h"
#include "tracking/fastrak_protocol.h"

namespace scanpaint::tracking {

std::array<char, kOpenTrackPacketBytes> encode_opentrack_packet(const std::array<double, 6>& values) {
  std::array<char, kOpenTrackPacketBytes> out{};
  for (std::size_t i = 0; i < 6; ++i) {
    const auto bits = std::bit_cast<std::uint64_t>(values[i]);
    for (std::size_t b = 0; b < 8; ++b) out[i * 8 + b] = static_cast<char>((bits >> (8 * b)) & 0xFFu);
  }
  return out;
}

std::optional<std::array<double, 6>> decode_opentrack_packet(std::string_view datagram) {
  if (datagram.size() != kOpenTrackPacketBytes) return std::nullopt;
  std::array<double, 6> values{};
  for (std::size_t i = 0; i < 6; ++i) {
    std::uint64_t bits = 0;
    for (std::size_t b = 0; b < 8; ++b) {
      bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(datagram[i * 8 + b])) << (8 * b);
    }
    values[i] = std::bit_cast<double>(bits);
    if (!std::isfinite(values[i])) return std::nullopt;
  }
  return values;
}

PoseSample sample_from_opentrack(const std::array<double, 6>& v, int station, bool pressed) {
  PoseSample s;
  s.station = station;
  s.position = Eigen::Vector3d(v[0], v[1], v[2]);
  s.orientation = fastrak::quaternion_from_euler_deg(Eigen::Vector3d(v[3], v[4], v[5]));
  s.pressed = pressed;
  return s;
}

OpenTrackSource::OpenTrackSource(OpenTrackConfig config)
    : PoseSource(config.queue_capacity), config_(std::move(config)) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(config_.port);
  if (::inet_pton(AF_INET, config_.address.c_str(), &addr.sin_addr) != 1) {
    throw InvalidInput("opentrack: '" + config_.address + "' is not an IPv4 address");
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

OpenTrackSource::~OpenTrackSource() {
  stop();
  if (fd_ >= 0) ::close(fd_);
}

std::string OpenTrackSource::name() const {
  return "opentrack udp " + config_.address + ":" + std::to_string(bound_port_ ? bound_port_ : config_.port);
}

void OpenTrackSource::run(std::stop_token stop) {
  set_status(SourceStatus::running, "listening on " + name());
  // One byte more than a packet, so that an oversized datagram shows as such instead of being truncated
  // to a valid-looking 48.
  char buffer[kOpenTrackPacketBytes + 1];
  while (!stop.stop_requested()) {
    pollfd pfd{fd_, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, 50);
    if (ready < 0 && errno != EINTR) {
      set_status(SourceStatus::failed, std::string("poll failed: ") + std::strerror(errno));
      return;
    }
    if (ready <= 0) continue;
    std::optional<std::array<double, 6>> newest;
    while (true) {
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, MSG_TRUNC);
      if (n < 0) {
        if (errno == EINTR) continue;
        break;  // EAGAIN: nothing more waiting
      }
      const auto size = static_cast<std::size_t>(n);
      auto values = size <= sizeof buffer ? decode_opentrack_packet(std::string_view(buffer, size)) : std::nullopt;
      if (values) {
        newest = values;
      } else {
        counters_.malformed.fetch_add(1);
      }
    }
    if (newest) {
      PoseSample s = sample_from_opentrack(*newest, config_.station, config_.pressed);
      s.received = std::chrono::steady_clock::now();
      s.t_s = seconds_since_start(s.received);
      publish(s);
    }
  }
}

}  // namespace scanpaint::tracking
