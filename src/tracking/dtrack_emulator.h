#pragma once
// A DTrack controller, written from ../shared/specs/dtrack.md: it measures the virtual world
// (virtual_world.h) — the same scripted strokes, scans and pivots the virtual Fastrak plays — and sends one
// ASCII datagram per frame over UDP, as DTrack's output does.
//
//  [X] `fr` (counting at the frame rate from first_frame), `ts` or `ts2` (the time of day of frame 0 chosen,
//      or now), `6dcal`, `6d`, and a Flystick line (`6df2`, or the old `6df`); CR LF (or LF) line ends,
//      3 decimals for millimetres, 6 for matrix entries (the encoder of dtrack_protocol.h).
//  [X] The stylus is a `6d` body or a Flystick (`pressed` on the paint button; while pressed, controller 1
//      carries dtrack_emulated_force(t) in `6df2`); the object optionally carries a `6d` body. Flysticks
//      0..id are listed, the ones that are not the stylus untracked (quality -1, zero matrix), as DTrack lists
//      every defined Flystick.
//  [X] With extra_lines: a `3d` line, an unknown line and a `6d` body that has no role, which a receiver must
//      skip.
//  [X] Script time of frame k is k / rate_hz exactly (the world's motion does not depend on the host's
//      timing); when the host falls behind, frames are skipped and the counter jumps, as lost datagrams do.
//  [X] Noise (Gaussian, per axis), faults: garbage datagrams (random bytes without an 'f', so never a
//      frame), truncated datagrams, a body lost for a while (the stylus or the object), a paused sender
//      (no datagrams, the counter runs on).
//  [ ] No remote command channel, no multicast, no Flystick feedback.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include "tracking/dtrack_protocol.h"
#include "tracking/dtrack_source.h"
#include "tracking/virtual_world.h"

namespace scanpaint::tracking {

inline constexpr double kMmPerInch = 25.4;

struct DTrackFaultPlan {
  double garbage_probability = 0;   //!< per frame: a datagram of 1–64 random bytes sent before it
  double truncate_probability = 0;  //!< per frame: the datagram cut short at a random byte
  //! Script time from which the stylus (or the object's body) is not tracked, and for how long.
  std::optional<double> lose_stylus_at_s;
  double lose_stylus_for_s = 1.0;
  std::optional<double> lose_object_at_s;
  double lose_object_for_s = 1.0;
  //! Script time of a pause: no datagram for pause_for_s (the frame counter keeps counting).
  std::optional<double> pause_at_s;
  double pause_for_s = 1.0;
};

//! Parses "garbage=0.01,truncate=0.02,lose=3:1,lose-object=4:0.5,pause=5:2" (any subset, any order;
//! lose, lose-object and pause are T or T:D in seconds, D 1 s when not given). Throws InvalidInput naming
//! the bad entry.
DTrackFaultPlan parse_dtrack_fault_plan(std::string_view text);

//! The emulated Flystick's analog value while the paint button is held (0 otherwise): a slow swell between
//! 0.2 and 0.9, so that force is seen to follow the script.
float dtrack_emulated_force(double script_t_s, bool pressed);

struct DTrackEmulatorConfig {
  //! Where to send (IPv4 address or host name) and the port.
  std::string host = "127.0.0.1";
  std::uint16_t port = kDTrackDefaultPort;
  double rate_hz = 60;
  DTrackStylusKind stylus_kind = DTrackStylusKind::body;
  int stylus_id = 0;
  dtrack::FlystickFormat flystick_format = dtrack::FlystickFormat::new_6df2;
  int paint_button = 0;
  //! A `6d` body fixed to the object (the world's object sensor); unset for none.
  std::optional<int> object_body_id;
  //! From the stylus body's origin to its physical tip, body frame, millimetres.
  Eigen::Vector3d stylus_tip_offset_mm = Eigen::Vector3d::Zero();
  double noise_mm = 0;
  double noise_deg = 0;
  bool use_ts2 = false;
  std::uint32_t latency_us = 3500;  //!< sent in `ts2`
  //! Time of day (UTC seconds) of frame 0; unset: the host's clock at start().
  std::optional<double> start_time_of_day_s;
  std::uint32_t first_frame = 0;
  bool extra_lines = true;
  std::string line_end = "\r\n";
  DTrackFaultPlan faults;
  std::uint64_t seed = 1;
};

//! One frame as the emulator produced it (reported from its thread, after sending).
struct DTrackEmission {
  std::chrono::steady_clock::time_point sent;
  double script_t_s = 0;
  std::uint32_t frame = 0;
  double time_of_day_s = 0;  //!< as sent (microsecond resolution)
  bool paused = false;       //!< not sent: the sender was paused
  bool garbage_before = false;
  bool truncated = false;
  bool stylus_tracked = false;
  bool object_tracked = false;
  //! The truth, tracker frame (millimetres; the world's inches times 25.4), without noise: the stylus tip
  //! and rotation, the button and force, the object body's pose.
  Eigen::Vector3d stylus_tip_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond stylus_orientation = Eigen::Quaterniond::Identity();
  bool pressed = false;
  float force = 0;
  Eigen::Vector3d object_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond object_orientation = Eigen::Quaterniond::Identity();
  std::string datagram;  //!< the bytes sent (cut short when truncated)
};

struct DTrackEmulatorStats {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_skipped = 0;  //!< the host fell behind the frame rate
  std::uint64_t frames_paused = 0;
  std::uint64_t garbage_sent = 0;
  std::uint64_t truncated = 0;
  std::uint64_t send_errors = 0;
};

class DTrackEmulator {
 public:
  //! Throws InvalidInput for a rate outside (0, 1000] Hz, negative noise, a probability outside 0..1, a
  //! negative id, a stylus and object body with the same id, a paint button outside 0..15, or a host that
  //! does not resolve to an IPv4 address.
  DTrackEmulator(std::shared_ptr<const VirtualWorld> world, DTrackEmulatorConfig config);
  ~DTrackEmulator();
  DTrackEmulator(const DTrackEmulator&) = delete;
  DTrackEmulator& operator=(const DTrackEmulator&) = delete;

  //! Must be set before start().
  void set_emission_callback(std::function<void(const DTrackEmission&)> callback);
  //! Opens the socket and starts sending; the script clock starts now. Throws IoError when no socket.
  void start();
  //! Stops sending. Never throws.
  void stop() noexcept;

  const VirtualWorld& world() const { return *world_; }
  const DTrackEmulatorConfig& config() const { return config_; }
  DTrackEmulatorStats stats() const;
  //! Seconds since start(); negative before.
  double script_time_s() const;
  bool script_finished() const { return script_time_s() >= world_->script_duration_s(); }

 private:
  void run(std::stop_token stop);
  void send_frame(std::uint64_t k, std::chrono::steady_clock::time_point now);
  void send_bytes(std::string_view bytes);

  std::shared_ptr<const VirtualWorld> world_;
  DTrackEmulatorConfig config_;
  std::function<void(const DTrackEmission&)> callback_;
  std::mt19937_64 rng_;
  int fd_ = -1;
  std::uint32_t address_ = 0;  // network order
  std::int64_t start_epoch_us_ = 0;
  mutable std::mutex mutex_;  // guards stats_
  DTrackEmulatorStats stats_;
  std::atomic<std::int64_t> start_ns_{-1};
  std::jthread thread_;
};

}  // namespace scanpaint::tracking
