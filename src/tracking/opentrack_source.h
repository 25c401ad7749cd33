#pragma once
// OpenTrack's "UDP over network" output: one 48-byte datagram of six little-endian doubles, x, y, z in
// centimetres and yaw, pitch, roll in degrees, no header and no timestamp.
//
//  [X] Bound to 127.0.0.1 unless told otherwise; port 4242 by default (0: the system picks one).
//  [X] Newest datagram wins: everything waiting is read and only the last valid one becomes a sample.
//  [X] Malformed datagrams (not 48 bytes, NaN or infinite values) counted and dropped.
//  [X] Orientation R = Rz(yaw) · Ry(pitch) · Rx(roll), the Fastrak's convention, so the stylus points along
//      the sensor's +X axis in both.
//  [ ] No button: `pressed` is the configured constant.
//  [ ] No device clock: samples are stamped on arrival; OpenTrack's own filtering latency is not known.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "tracking/pose_source.h"

namespace scanpaint::tracking {

inline constexpr std::size_t kOpenTrackPacketBytes = 48;

struct OpenTrackConfig {
  std::string address = "127.0.0.1";
  std::uint16_t port = 4242;
  bool pressed = false;
  int station = 1;
  std::size_t queue_capacity = 256;
};

//! x, y, z (cm), yaw, pitch, roll (degrees) as the 48 bytes OpenTrack sends.
std::array<char, kOpenTrackPacketBytes> encode_opentrack_packet(const std::array<double, 6>& values);
//! The six values of a datagram; nullopt when it is not 48 bytes or holds a NaN or infinity.
std::optional<std::array<double, 6>> decode_opentrack_packet(std::string_view datagram);
//! The sample a packet's values describe (position in cm); t_s and received are left to the caller.
PoseSample sample_from_opentrack(const std::array<double, 6>& values, int station, bool pressed);

class OpenTrackSource final : public PoseSource {
 public:
  //! Binds the socket now, so that errors surface here and port() is known before start(). Throws
  //! InvalidInput for an address that is not an IPv4 address, IoError when the bind fails (port in use).
  explicit OpenTrackSource(OpenTrackConfig config);
  ~OpenTrackSource() override;

  LengthUnit units() const override { return LengthUnit::cm; }
  std::string name() const override;
  //! The bound port (the system's choice when configured as 0).
  std::uint16_t port() const { return bound_port_; }

 protected:
  void run(std::stop_token stop) override;

 private:
  OpenTrackConfig config_;
  int fd_ = -1;
  std::uint16_t bound_port_ = 0;
};

}  // namespace scanpaint::tracking
