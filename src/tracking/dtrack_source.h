#pragma once
// ART DTrack2 / DTRACK3 receiver: the controller sends one ASCII datagram per measurement frame to the IP
// and port set in the DTrack frontend's output settings (see dtrack_protocol.h for the decoding).
//
//  [X] Bound to 0.0.0.0 (every interface) by default, as the DTrack controller is another machine; port 5000
//      (the value in ART's and VRPN's examples; DTrack has no fixed default). Port 0: the system picks one.
//      Unicast only: joining a multicast group is not done.
//  [X] Roles: the stylus (station 1) is a `6d` body or a Flystick (from `6df2` or `6df`), chosen by id; an
//      optional `6d` body on the object (station 2, the painter's object-reference station). A frame's
//      object sample is queued before its stylus sample, both with the frame's time.
//  [X] Flystick: one button (0 = the trigger) is `pressed`; optionally one analog controller becomes
//      PoseSample::force, clamped to 0..1 (its rest position and everything below give 0). A `6d` stylus
//      has no button: `pressed` is the configured constant and force is 0.
//  [X] Positions in millimetres (units() is LengthUnit::mm); orientation from the rotation matrix (body ->
//      room, so the stylus points along the body's +X axis as scanpaint expects: define the body that way
//      in DTrack, or calibrate the tip offset by pivoting).
//  [X] Newest frame wins: everything waiting is read and decoded, only the newest valid frame gives
//      samples; the others are counted as superseded.
//  [X] A body that is not tracked (absent from `6d`, or a Flystick with quality < 0) gives no sample for
//      its role in that frame; counted per role.
//  [X] Frame counter gaps (frames DTrack sent that never arrived, or never were sent) and restarts of the
//      counter are counted in DTrackStats.
//  [X] Malformed datagrams (decode errors, rotation blocks that are not rotations, datagrams over 32 KiB)
//      are counted in SourceCounters::malformed and the last error is kept in DTrackStats::last_error.
//  [X] No frame for silence_timeout: status `stalled` (connected, nothing arriving: DTrack stopped, or its
//      output goes elsewhere), back to `running` at the next frame (counted in SourceCounters::resyncs).
//  [X] Time: PoseSample::t_s is DTrack's own clock, the time of day in seconds from `ts` (or `ts2`),
//      continued across midnight (86400 is added at each wrap), so that the stylus and the object of one
//      frame share one exact time and intervals are the controller's. A frame without a timestamp line is
//      stamped with seconds since start() instead (enable `ts` in DTrack's output to avoid mixing the two).
//      `received` is the datagram's arrival; estimated_device_latency() is `ts2`'s latency when sent.
//  [ ] The stateful-firewall handshake (UDP to the controller's port 50107) and the remote command channel
//      (starting/stopping tracking over TCP 50105) are not used: start DTrack's measurement in its frontend.
//  [ ] `6di` hybrid bodies and `6dmt2` measurement tools are skipped (not a stylus role).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "tracking/dtrack_protocol.h"
#include "tracking/pose_source.h"

namespace scanpaint::tracking {

inline constexpr std::uint16_t kDTrackDefaultPort = 5000;
inline constexpr int kDTrackStylusStation = 1;
inline constexpr int kDTrackObjectStation = 2;

enum class DTrackStylusKind {
  body,      //!< a `6d` standard body (no button)
  flystick,  //!< a Flystick (`6df2`, or the old `6df`), its buttons and analog controllers
};

struct DTrackConfig {
  //! IPv4 address to bind: 0.0.0.0 receives on every interface (the controller is another machine).
  std::string address = "0.0.0.0";
  std::uint16_t port = kDTrackDefaultPort;
  DTrackStylusKind stylus_kind = DTrackStylusKind::body;
  //! The stylus's body id (`6d`, from 0: DTrack's calibration index) or Flystick id; delivered as station 1.
  int stylus_id = 0;
  //! A `6d` body fixed to the object, delivered as station 2; unset for none. Must differ from a `6d`
  //! stylus's id.
  std::optional<int> object_body_id;
  //! Flystick stylus: the button that paints (0 = the front trigger, 1.. right to left).
  int paint_button = 0;
  //! Flystick stylus: the analog controller whose value (clamped to 0..1) becomes PoseSample::force; unset:
  //! force 0. 0 = horizontal, 1 = vertical (joystick up gives force).
  std::optional<int> force_controller;
  //! `6d` stylus: the constant `pressed` of its samples.
  bool pressed = false;
  //! No valid frame for this long: status `stalled`.
  std::chrono::milliseconds silence_timeout{1000};
  std::size_t queue_capacity = 256;
};

//! Counts beyond SourceCounters, for the Tracker panel and for tests.
struct DTrackStats {
  std::uint64_t frames = 0;             //!< datagrams that decoded
  std::uint64_t frames_superseded = 0;  //!< decoded, but a newer one was waiting (newest wins)
  std::uint64_t frames_missing = 0;     //!< counter values skipped between consecutive frames
  std::uint64_t counter_restarts = 0;   //!< the counter went backwards (DTrack restarted, or reordering)
  std::uint64_t stylus_not_tracked = 0;  //!< frames used without the stylus (absent or quality < 0)
  std::uint64_t object_not_tracked = 0;  //!< frames used without the object's body (when configured)
  std::uint64_t skipped_lines = 0;       //!< lines of other kinds (3d, 6di, ...), in decoded frames
  std::optional<std::uint32_t> last_frame;  //!< the newest frame counter seen
  std::string last_error;                   //!< the newest malformed datagram's reason
};

//! The samples one decoded frame gives for the configured roles (t_s and received left to the caller).
struct DTrackFrameSamples {
  std::optional<PoseSample> stylus;  //!< station 1; unset when not in the frame or not tracked
  std::optional<PoseSample> object;  //!< station 2; unset without an object body or when not tracked
  //! Set when a role's body was reported tracked but its rotation block is not a rotation (no sample).
  std::string error;
};
DTrackFrameSamples samples_from_dtrack_frame(const dtrack::Frame& frame, const DTrackConfig& config);

class DTrackSource final : public PoseSource {
 public:
  //! Checks the configuration and binds the socket now, so that errors surface here and port() is known
  //! before start(). Throws InvalidInput for an address that is not IPv4, a negative id, a `6d` stylus and
  //! object with the same id, a button outside 0..15 or a controller outside 0..7 (or either with a `6d`
  //! stylus), a non-positive silence timeout; IoError when the bind fails (port in use).
  explicit DTrackSource(DTrackConfig config);
  ~DTrackSource() override;

  LengthUnit units() const override { return LengthUnit::mm; }
  //! A Flystick stylus with a force controller.
  bool has_force() const override { return config_.force_controller.has_value(); }
  //! "dtrack udp 0.0.0.0:5000".
  std::string name() const override;
  std::chrono::nanoseconds estimated_device_latency() const override;
  //! The bound port (the system's choice when configured as 0).
  std::uint16_t port() const { return bound_port_; }
  const DTrackConfig& config() const { return config_; }
  DTrackStats stats() const;

 protected:
  void run(std::stop_token stop) override;

 private:
  void use_frame(const dtrack::Frame& frame, std::chrono::steady_clock::time_point received);
  double frame_time_s(const dtrack::Frame& frame, std::chrono::steady_clock::time_point received);
  void count_frame(const dtrack::Frame& frame);
  void reject(std::string message);

  DTrackConfig config_;
  int fd_ = -1;
  std::uint16_t bound_port_ = 0;
  std::atomic<std::int64_t> latency_ns_{0};
  // The thread's clock state: the previous time of day and the days added for midnights passed.
  std::optional<double> last_time_of_day_s_;
  double day_offset_s_ = 0;
  mutable std::mutex stats_mutex_;
  DTrackStats stats_;
};

}  // namespace scanpaint::tracking
