#pragma once
// A VRPN server written from ../shared/specs/vrpn.md, playing the virtual world (virtual_world.h): the same
// hand and the same object as the virtual Fastrak, reported in metres. Tests run it on 127.0.0.1 port 0;
// `scanpaint emulate vrpn` runs it for users who have no tracker.
//
//  [X] TCP on `address:port`; with answer_lob, UDP on the same port for default clients' "<ip> <port>" lob
//      (the emulator connects back to that IPv4 address; host names are not resolved).
//  [X] Handshake: cookie, then (after the client's cookie) a UDP description on lob links (as vrpn_server
//      does; the client may ignore it), sender descriptions ("VRPN Control", the tracker, the button device),
//      type descriptions (the four connection types, Pos_Quat, Velocity, ping, pong, text, Button Change,
//      Button States), "vrpn_Button States" for the new link.
//  [X] Every 1/rate_hz: a Button Change when the hand's button changed, a Pos_Quat (and a zero Velocity,
//      which the client should skip) for the stylus sensor (the tip: the world's hand, inches → metres),
//      a Pos_Quat for the object's sensor and fixed poses for other_sensors. Timestamps: the system clock.
//  [X] Pings answered with a pong from the same sender; a ping to the button device also gets its states.
//  [X] One client at a time (a new connection replaces the old one, as a reconnecting client would).
//  [X] Faults: garbage bytes between messages, a Pos_Quat cut short (the stream goes on after it), a
//      disconnect (the client's socket closed mid-stream; it may reconnect), a pause (nothing written, not
//      even pongs, for a while).
//  [ ] UDP delivery of reports (a client's UDP description is ignored), logging, several clients at once.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tracking/virtual_world.h"
#include "tracking/vrpn_protocol.h"

namespace scanpaint::tracking {

struct VrpnFaultPlan {
  double garbage_probability = 0;   //!< per report cycle: 1–24 random bytes before its messages
  double truncate_probability = 0;  //!< per Pos_Quat: cut to 1..87 bytes, the next message follows at once
  //! Script time at which the client's socket is closed (once); the client may connect again.
  std::optional<double> disconnect_at_s;
  //! Script time of a pause: nothing is written for pause_for_s (reports of that time are not sent).
  std::optional<double> pause_at_s;
  double pause_for_s = 1.0;
};

//! Parses "garbage=0.01,truncate=0.01,disconnect=3,pause=5:1.5" (any subset, any order; times in seconds).
//! Throws InvalidInput naming the bad entry.
VrpnFaultPlan parse_vrpn_fault_plan(std::string_view text);

struct VrpnEmulatorConfig {
  std::string address = "127.0.0.1";
  std::uint16_t port = vrpn::kDefaultPort;  //!< 0: the system picks one (port() tells)
  bool answer_lob = true;
  std::string tracker_name = "Tracker0";
  //! The button device's sender; empty: the tracker's own sender carries the button.
  std::string button_name = "Button0";
  int stylus_sensor = 0;
  std::optional<int> object_sensor = 1;  //!< unset: no sensor on the object
  //! Sensors at fixed poses (a second stylus on the table), which a client should not take for either role.
  std::vector<int> other_sensors;
  int paint_button = 0;
  int button_count = 2;
  double rate_hz = 120;  //!< report cycles per second
  double noise_mm = 0;   //!< position noise, RMS per axis
  double noise_deg = 0;  //!< orientation noise, RMS per axis
  VrpnFaultPlan faults;
  std::uint64_t seed = 1;
};

//! One Pos_Quat as the emulator queued it (called from its thread).
struct VrpnEmission {
  std::chrono::steady_clock::time_point queued;
  double script_t_s = 0;
  vrpn::TimeValue time;  //!< the message's timestamp
  int sensor = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  //!< as sent
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d true_position_m = Eigen::Vector3d::Zero();  //!< before noise
  Eigen::Quaterniond true_orientation = Eigen::Quaterniond::Identity();
  bool pressed = false;  //!< the paint button's state as of this report
  bool truncated = false;
  std::size_t bytes_sent = 0;  //!< of the Pos_Quat message: 88, or fewer when truncated
};

struct VrpnEmulatorStats {
  std::uint64_t connections = 0;  //!< links that completed the handshake
  std::uint64_t lob_callbacks = 0;
  std::uint64_t reports_sent = 0;  //!< Pos_Quat messages queued whole
  std::uint64_t button_changes = 0;
  std::uint64_t pings = 0;
  std::uint64_t garbage_bursts = 0;
  std::uint64_t truncated = 0;
  std::uint64_t disconnects = 0;
  std::uint64_t cycles_skipped = 0;  //!< paused, or the client not reading
};

class VrpnEmulator {
 public:
  //! Binds now, so that port() is known before start(). Throws InvalidInput for an unusable configuration
  //! (rate, noise, probabilities, sensors, names), IoError when the address cannot be bound.
  VrpnEmulator(std::shared_ptr<const VirtualWorld> world, VrpnEmulatorConfig config);
  ~VrpnEmulator();
  VrpnEmulator(const VrpnEmulator&) = delete;
  VrpnEmulator& operator=(const VrpnEmulator&) = delete;

  //! Must be set before start().
  void set_emission_callback(std::function<void(const VrpnEmission&)> callback);
  void start();
  //! Stops and closes every socket. Never throws.
  void stop() noexcept;

  std::uint16_t port() const { return port_; }
  const VirtualWorld& world() const { return *world_; }
  VrpnEmulatorStats stats() const;
  //! Seconds since the first client's handshake; negative before that.
  double script_time_s() const;
  bool script_finished() const { return script_time_s() >= world_->script_duration_s(); }

 private:
  struct Link;
  void run(std::stop_token stop);
  void accept_client(int fd, bool lob);
  void drop_client() noexcept;
  void on_client_bytes(std::string_view bytes, std::chrono::steady_clock::time_point now);
  void send_greeting();
  void emit_cycle(std::chrono::steady_clock::time_point now);
  void flush(std::chrono::steady_clock::time_point now);
  bool paused(double t) const;

  std::shared_ptr<const VirtualWorld> world_;
  VrpnEmulatorConfig config_;
  std::function<void(const VrpnEmission&)> callback_;
  std::unique_ptr<Link> link_;
  std::mt19937_64 rng_;
  int tcp_fd_ = -1;
  int udp_fd_ = -1;
  std::uint16_t port_ = 0;
  mutable std::mutex mutex_;  // guards stats_
  VrpnEmulatorStats stats_;
  std::atomic<std::int64_t> script_start_ns_{-1};
  std::jthread thread_;
};

}  // namespace scanpaint::tracking
