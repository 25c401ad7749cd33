#pragma once
// The virtual Fastrak: a pseudo-terminal that answers the FASTRAK command set as the device would, and
// measures the virtual world (virtual_world.h) with the device's noise. The driver cannot tell it from a
// real one on a serial port.
//
//  [X] posix_openpt; the slave is linked at a path of your choice (replaced atomically, removed on exit).
//  [X] Commands P C c U u F f S W Ctrl-Y l O H N e R A B b x v; parameter commands end at CR or LF; commands
//      sent back to back are fine.
//  [X] ASCII and binary records of any supported output list (fastrak_protocol.h); status records.
//  [X] 120 Hz (configurable) shared by the active stations; a cycle whose records would take longer than
//      the cycle at the configured baud is dropped, as the device drops solutions.
//  [X] Station 1 the stylus (button on item 16, factory tip offset, N to change it); station 2 optionally a
//      sensor fixed to the object.
//  [X] Noise (Gaussian, per axis: 0.03 in position, 0.15 degrees orientation by default), field
//      distortion near a point, fault injection (garbage, dropped and truncated records, error codes, a
//      disconnect and return as a new pseudo-terminal at the same path, power-cycled; a power cycle in place).
//  [ ] Alignment frames, boresight, hemisphere switching, filters: accepted, not modelled.

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include "tracking/fastrak_protocol.h"
#include "tracking/virtual_world.h"

namespace scanpaint::tracking {

struct FieldDistortion {
  Eigen::Vector3d centre_in = Eigen::Vector3d::Zero();
  double radius_in = 4.0;
  //! Peak displacement (at the centre, pushing away from it) and peak twist about the tracker's Z axis.
  double strength_in = 0.5;
  double twist_deg = 2.0;
};

struct FaultPlan {
  double garbage_probability = 0;   //!< per cycle: 1–24 random bytes before its records
  double drop_probability = 0;      //!< per record: not sent
  double truncate_probability = 0;  //!< per record: cut short (a partial record)
  double error_probability = 0;     //!< per record: header error code 'E'
  //! Script time of a disconnect (the pseudo-terminal closes; a new one appears at the link after
  //! disconnect_for_s, the device power-cycled); unset for none.
  std::optional<double> disconnect_at_s;
  double disconnect_for_s = 1.0;
  //! Script time of a power cycle on a connected line: the device falls silent in its power-up state.
  std::optional<double> reset_at_s;
};

//! Parses "garbage=0.01,drop=0.02,truncate=0.01,error=0.01,disconnect=3:1,reset=5" (any subset, any order;
//! disconnect=T or T:D and reset=T in seconds). Throws InvalidInput naming the bad entry.
FaultPlan parse_fault_plan(std::string_view text);

struct VirtualFastrakConfig {
  std::filesystem::path link;
  double rate_hz = 120;
  double noise_in = 0.03;
  double noise_deg = 0.15;
  //! 0: the line is never the bottleneck.
  int baud = 115200;
  bool reference_sensor = false;
  //! From the stylus sensor to its physical tip, sensor frame, inches.
  Eigen::Vector3d stylus_tip_offset_in = Eigen::Vector3d::Zero();
  //! The tip offset the device applies at power-up (N changes it); the factory calibration of the stylus.
  std::optional<Eigen::Vector3d> factory_tip_offset_in;  // unset: stylus_tip_offset_in
  std::optional<FieldDistortion> distortion;
  FaultPlan faults;
  std::uint64_t seed = 1;
  //! Silence after Ctrl-Y.
  double reinitialize_s = 0.2;
};

//! One record as the device produced it, for tests and benchmarks (called from the device's thread).
struct Emission {
  std::chrono::steady_clock::time_point written;  //!< when its last byte went to the pseudo-terminal
  double script_t_s = 0;
  int station = 1;
  //! What the device would report without noise or distortion (tracker frame, inches): the sensor position
  //! plus its configured tip offset, and the sensor's orientation.
  Eigen::Vector3d true_position_in = Eigen::Vector3d::Zero();
  Eigen::Quaterniond true_orientation = Eigen::Quaterniond::Identity();
  //! What it did report (inches, before quantization).
  Eigen::Vector3d reported_position_in = Eigen::Vector3d::Zero();
  Eigen::Quaterniond reported_orientation = Eigen::Quaterniond::Identity();
  bool pressed = false;
  char error_code = ' ';
  bool truncated = false;
};

struct VirtualFastrakStats {
  std::uint64_t cycles = 0;
  std::uint64_t records_sent = 0;
  std::uint64_t records_dropped = 0;  //!< faults, and cycles the line had no room for
  std::uint64_t commands = 0;
  std::uint64_t rejected_commands = 0;
  std::uint64_t disconnects = 0;
};

class VirtualFastrak {
 public:
  //! Throws InvalidInput for a rate, noise, baud or probability out of range.
  VirtualFastrak(std::shared_ptr<const VirtualWorld> world, VirtualFastrakConfig config);
  ~VirtualFastrak();
  VirtualFastrak(const VirtualFastrak&) = delete;
  VirtualFastrak& operator=(const VirtualFastrak&) = delete;

  //! Must be set before start().
  void set_emission_callback(std::function<void(const Emission&)> callback);
  //! Opens the pseudo-terminal, links it and starts answering. Throws IoError when the pseudo-terminal
  //! cannot be made or the link cannot be placed (a non-link file is in the way).
  void start();
  //! Stops, closes the pseudo-terminal and removes the link. Never throws.
  void stop() noexcept;

  const std::filesystem::path& link() const { return config_.link; }
  //! The current slave device (/dev/pts/N); changes after a disconnect.
  std::filesystem::path slave_path() const;
  const VirtualWorld& world() const { return *world_; }
  VirtualFastrakStats stats() const;
  //! Seconds since the host first asked for data (C or P); negative before that.
  double script_time_s() const;
  bool script_finished() const { return script_time_s() >= world_->script_duration_s(); }

 private:
  struct DeviceState;
  void open_terminal();
  void close_terminal() noexcept;
  void run(std::stop_token stop);
  void handle(const fastrak::Command& command, std::chrono::steady_clock::time_point now);
  void emit_cycle(std::chrono::steady_clock::time_point now, bool polled);
  void flush_output();
  void power_up();

  std::shared_ptr<const VirtualWorld> world_;
  VirtualFastrakConfig config_;
  std::function<void(const Emission&)> callback_;
  std::unique_ptr<DeviceState> state_;
  std::mt19937_64 rng_;
  int master_fd_ = -1;
  int slave_fd_ = -1;
  std::filesystem::path slave_path_;
  mutable std::mutex mutex_;  // guards slave_path_ and stats_
  VirtualFastrakStats stats_;
  std::atomic<std::int64_t> script_start_ns_{-1};
  std::jthread thread_;
};

}  // namespace scanpaint::tracking
