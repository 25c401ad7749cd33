#pragma once
// Polhemus FASTRAK on a serial port (RS-232, USB serial, or the virtual device's pseudo-terminal).
//
//  [X] termios set-up: 8N1, raw, no flow control; baud configurable (115200 by default); advisory lock.
//  [X] Initialization: stop continuous output, check the status record, per station l/R/b/H/O, stations not
//      wanted switched off, stylus tip offset (N), units (U/u), ASCII or binary (F/f), status checked again.
//  [X] Continuous output (C) and polled output (P at a configurable rate).
//  [X] ASCII and binary records; output items 0, 1, 2, 4, 5, 6, 7, 11, 16 (fastrak_protocol.h).
//  [X] Resynchronization after garbage, partial records and stray status records; counted.
//  [X] Record error codes: PoseSample::status low byte and SourceCounters::device_errors.
//  [X] Disconnect (EOF, EIO, hang-up) detected; reconnection with exponential back-off, then re-initialized.
//  [X] A silent device (power-cycled, reset) is re-initialized after silence_timeout.
//  [X] Several stations (e.g. a stylus and a reference sensor on the object); 120 Hz is shared among them.
//  [ ] Extended-precision items (52, 54, 61), timestamps, frame counts.
//  [ ] Alignment frames (A), boresight (B), filters (x, v), hemisphere tracking: left at the device's state
//      except R (reset alignment) and b (unboresight), which initialization sends.
//  [ ] Stylus button modes (e): the button is read from item 16 as the device's default mode reports it.

#include <Eigen/Core>
#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tracking/fastrak_protocol.h"
#include "tracking/pose_source.h"

namespace scanpaint::tracking {

class SerialPort;

struct FastrakConfig {
  std::filesystem::path port;
  int baud = 115200;
  //! Active stations, 1..4.
  std::vector<int> stations{1};
  //! The station whose button (item 16) and tip offset matter.
  int stylus_station = 1;
  fastrak::Format format = fastrak::Format::binary;
  //! Must contain position (2) and an orientation (11, 4, or 5 and 6), and end with 1.
  std::vector<int> output_list = fastrak::driver_output_list();
  //! LengthUnit::in or LengthUnit::cm.
  LengthUnit units = LengthUnit::in;
  bool continuous = true;
  //! Polled mode only (the paper polled at about 30 Hz).
  double poll_rate_hz = 30;
  Eigen::Vector3d hemisphere = Eigen::Vector3d::UnitX();
  //! Sent as N<stylus>,x,y,z (sensor frame, in `units`) when set; the device then reports the tip.
  std::optional<Eigen::Vector3d> tip_offset;
  //! Pause after each initialization command (a real device needs one; the virtual one does not).
  std::chrono::milliseconds command_pause{50};
  std::chrono::milliseconds response_timeout{1500};
  //! No record for this long while running: re-initialize.
  std::chrono::milliseconds silence_timeout{1500};
  std::chrono::milliseconds reconnect_initial{100};
  std::chrono::milliseconds reconnect_max{2000};
  std::size_t queue_capacity = 1024;
  std::string line_ending = "\r\n";
};

//! Throws InvalidInput naming the setting that is unusable (no stations, a station outside 1..4, a list
//! without position or orientation, units other than in/cm, a poll rate <= 0, an unsupported baud rate).
void validate_fastrak_config(const FastrakConfig& config);

//! Converts one record of the given station into a sample (without t_s/received); nullopt when the record
//! lacks a position or orientation.
std::optional<PoseSample> sample_from_record(const fastrak::Record& record, int stylus_station);

class FastrakSource final : public PoseSource {
 public:
  //! Validates the configuration (throws as validate_fastrak_config); opens nothing until start().
  explicit FastrakSource(FastrakConfig config);
  ~FastrakSource() override;

  LengthUnit units() const override { return config_.units; }
  std::string name() const override { return "fastrak " + config_.port.string(); }
  //! The device's ~4 ms plus the wire time of one cycle's records at the configured baud.
  std::chrono::nanoseconds estimated_device_latency() const override;
  //! Parser counters (records, bytes discarded, resyncs, rejected) summed over all connections.
  fastrak::ParserCounters parser_counters() const;

 protected:
  void run(std::stop_token stop) override;

 private:
  enum class Outcome { ok, disconnected, stopped };
  Outcome initialize(SerialPort& port, std::stop_token stop, std::string& message);
  Outcome stream(SerialPort& port, std::stop_token stop, std::string& message);
  void publish_records(std::vector<fastrak::Record>& records, std::chrono::steady_clock::time_point received);
  void sync_parser_counters();

  FastrakConfig config_;
  fastrak::RecordParser parser_;
  fastrak::ParserCounters parser_counters_snapshot_;
  mutable std::mutex parser_mutex_;
};

}  // namespace scanpaint::tracking
