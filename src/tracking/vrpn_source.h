#pragma once
// A VRPN tracker and button client (../shared/specs/vrpn.md): OptiTrack, Vicon, ART, Polhemus Liberty and
// most lab trackers stream through a vrpn_server. One TCP connection carries the tracker's `Pos_Quat`
// reports and, when configured, a button device's changes.
//
//  [X] Device names as VRPN users write them (parse_vrpn_device): "Tracker0@host", "Tracker0@host:3884",
//      "Tracker0@tcp://host:3883", "Tracker0@tcp:host:3883", "Tracker0@x-vrpn://host:3883"; port 3883 by
//      default.
//  [X] A `tcp://` (or `tcp:`) name connects straight to the server's TCP port. A plain (or `x-vrpn://`) name
//      does what a default VRPN client does: it listens on an ephemeral TCP port on the address that routes
//      to the server and sends the server's UDP port "<ip> <port>\0" every 2 s until the server connects
//      back.
//  [X] Handshake: cookies exchanged ("vrpn: ver. 07.38"; another major version is refused with a clear
//      message, status `failed`), the client's sender and ping type described, a ping per device at start
//      and every second until its pong. No UDP description is sent, so the server sends everything over TCP.
//  [X] Sensors per role: `stylus_sensor` is delivered as station 1 (with the paint button), `object_sensor`
//      (optional) as station 2; reports of other sensors are ignored (counted in ignored_reports()).
//  [X] Button: "vrpn_Button States" (sent by the server on connection and after pings) and "vrpn_Button
//      Change" set the paint button's state, carried by every following station-1 sample. The button device
//      may be a different sender (e.g. "Button0") on the same server, or the tracker's own sender.
//  [X] The server's timestamps are kept: t_s = the first report's arrival in seconds since start(), plus
//      the server's time since that first report (microseconds exact), so sample spacing is the server's.
//      clock_anchor() gives the offset back: server time = anchor.first_server_us * 1e-6 + (t_s -
//      anchor.first_t_s).
//  [X] Units: metres (PoseSample::position as the server reports it); quaternion x, y, z, w on the wire.
//  [X] Garbage, truncated and malformed messages counted (bytes_discarded, resyncs, malformed) and skipped
//      (vrpn_protocol.h: the stream resynchronizes), never fatal.
//  [X] Reconnection: EOF, a socket error, a refused connection or no answer at all for `dead_timeout`
//      (pings unanswered) → `disconnected`, then `connecting` with exponential back-off, then `running`.
//  [X] No report for `silence_timeout` while connected → `stalled` (pinging); the next report → `running`.
//  [ ] A button device on another server than the tracker (refused by validate_vrpn_config).
//  [ ] UDP delivery of reports (the client never offers a UDP port), IPv6 literals, velocity,
//      acceleration, analog channels (force), the tracker-to-room and unit-to-sensor transforms (not
//      requested: positions are taken as the server reports them).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "tracking/pose_source.h"
#include "tracking/vrpn_protocol.h"

namespace scanpaint::tracking {

//! A device name as VRPN users write it, taken apart.
struct VrpnDevice {
  std::string sender;  //!< before the '@': the server's name for the device ("Tracker0")
  std::string host;    //!< a host name or an IPv4 address
  std::uint16_t port = vrpn::kDefaultPort;
  //! A "tcp://" or "tcp:" name: connect straight to the server's TCP port. Otherwise the UDP lob.
  bool direct_tcp = false;
  //! As VRPN would write it back: "Tracker0@host:3883" or "Tracker0@tcp://host:3883".
  std::string to_string() const;
};

//! Parses "Sender@location", location one of "host", "host:port", "tcp://host[:port]", "tcp:host[:port]",
//! "x-vrpn://host[:port]". Throws InvalidInput naming the text and what is wrong: no '@', an empty or too
//! long (> 95 characters) sender, an empty host, a host with spaces or '@' or '/', a port that is not
//! 1..65535, an unknown scheme ("udp://", "http://").
VrpnDevice parse_vrpn_device(std::string_view text);

struct VrpnConfig {
  //! The tracker device, e.g. "Tracker0@localhost" or "Tracker0@tcp://10.0.0.5:3883".
  std::string tracker = "Tracker0@localhost";
  //! VRPN sensor numbers (0-based, as the server numbers them).
  int stylus_sensor = 0;                 //!< delivered as station 1
  std::optional<int> object_sensor;      //!< delivered as station 2 (the object's reference sensor)
  //! The button device: a sender name on the tracker's server ("Button0"), or a full name on the same
  //! server ("Button0@localhost"); unset: no button (pressed stays false).
  std::optional<std::string> button;
  int paint_button = 0;  //!< the button number (0-based) that paints
  std::chrono::milliseconds connect_timeout{4000};  //!< per attempt: TCP connect, or waiting for the call back
  std::chrono::milliseconds reconnect_initial{100};
  std::chrono::milliseconds reconnect_max{2000};
  std::chrono::milliseconds silence_timeout{1000};  //!< no report for this long: `stalled`
  std::chrono::milliseconds dead_timeout{10000};    //!< nothing at all (no pong either): reconnect
  std::size_t queue_capacity = 1024;
};

//! Throws InvalidInput naming the setting: a malformed device name, a sensor outside 0..65535, the object's
//! sensor equal to the stylus's, a button outside 0..255, a button device on another server, non-positive
//! timeouts or back-off, a queue capacity of 0.
void validate_vrpn_config(const VrpnConfig& config);

//! Maps the server's clock to t_s (see the header comment).
struct VrpnClockAnchor {
  std::int64_t first_server_us = 0;
  double first_t_s = 0;
};

class VrpnSource final : public PoseSource {
 public:
  //! Validates the configuration (throws as validate_vrpn_config); connects nothing until start().
  explicit VrpnSource(VrpnConfig config);
  ~VrpnSource() override;

  LengthUnit units() const override { return LengthUnit::m; }
  std::string name() const override { return "vrpn " + tracker_.to_string(); }
  const VrpnDevice& tracker_device() const { return tracker_; }
  //! Set once the first report has arrived.
  std::optional<VrpnClockAnchor> clock_anchor() const;
  //! Decoder counters summed over all connections.
  vrpn::DecoderCounters decoder_counters() const;
  //! Reports of sensors that are neither the stylus's nor the object's.
  std::uint64_t ignored_reports() const { return ignored_reports_.load(); }
  //! Pongs received (the server is alive even when no report flows).
  std::uint64_t pongs() const { return pongs_.load(); }

 protected:
  void run(std::stop_token stop) override;

 private:
  enum class Outcome { ok, disconnected, stopped, failed };
  Outcome open(std::stop_token stop, int& fd, std::string& message);
  //! Handshake and reports until the link ends; handshake_done tells whether the link came up.
  Outcome stream(int fd, std::stop_token stop, std::string& message, bool& handshake_done);
  void handle(const vrpn::Event& event, std::chrono::steady_clock::time_point received);
  void sync_counters();

  VrpnConfig config_;
  VrpnDevice tracker_;
  std::string button_sender_;  // empty: no button
  vrpn::StreamDecoder decoder_;
  vrpn::DecoderCounters decoder_counters_;  // a copy of decoder_'s, for other threads
  mutable std::mutex mutex_;                // guards decoder_counters_ and anchor_
  std::optional<VrpnClockAnchor> anchor_;
  bool pressed_ = false;
  std::chrono::steady_clock::time_point last_report_{};
  std::atomic<std::uint64_t> ignored_reports_{0};
  std::atomic<std::uint64_t> pongs_{0};
};

}  // namespace scanpaint::tracking
