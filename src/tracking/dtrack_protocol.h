#pragma once
// ART DTrack2 / DTRACK3 measurement output: one UDP datagram of ASCII lines per measurement frame (see
// ../shared/specs/dtrack.md). The decoder is separate from the socket so that it can be fuzzed, and the
// encoder is the one the DTrack emulator (dtrack_emulator.h) sends with, so both make the same choices.
//
//  [X] `fr` frame counter (must be the first line), `ts` timestamp (seconds since 00:00 UTC), `ts2`
//      (seconds since the Unix epoch, microseconds, latency); the time of day is derived from `ts2` as
//      DTrack's SDK does (epoch seconds modulo 86400).
//  [X] `6dcal` (kept), `6d` standard bodies, `6df` (old) and `6df2` (new) Flysticks with buttons and analog
//      controllers. Every other line (`3d`, `6di`, `6dmt2`, `gl`, future ones) is skipped and counted.
//  [X] Lines end at any run of CR and/or LF; a NUL at the start of a line ends the datagram.
//  [X] Blocks `[...]`: the numbers a block must have are read, extra numbers in it ignored (older DTrack2
//      appends three Euler angles to position blocks); numbers are read with std::from_chars (no locale).
//  [X] Every count is checked against the blocks that follow; a block with too few numbers, a missing
//      block, a non-finite number, a count over a limit, or anything after the last block is an error that
//      names the line and the item ("line 4 (6d): body 2 of 3: rotation block has 7 numbers, needs 9").
//      One bad line rejects the whole datagram (a truncated datagram must not deliver half a frame).
//  [X] Not tracked: `6d` lists only tracked bodies; Flysticks are all listed, with quality -1 (and an
//      all-zero matrix) when not tracked. Callers check quality >= 0 before using the pose.
//  [ ] Euler angles are never used (the matrix is); `6di`, `6dmt2`, `3d`, fingertracking are not decoded.
//
// Rotation blocks are the 3x3 matrix column by column: b0 b1 b2 is the first column. The matrix maps
// body coordinates to room coordinates (room = R * body + s); positions are millimetres.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace scanpaint::tracking::dtrack {

//! The receive buffer of ART's SDK: a larger datagram is not a DTrack frame.
inline constexpr std::size_t kMaxDatagramBytes = 32768;
//! The SDK's limits for one `6df2` Flystick.
inline constexpr int kMaxFlystickButtons = 16;
inline constexpr int kMaxFlystickControllers = 8;
//! The old `6df` format always gives 8 buttons (the bit mask) and 2 joystick values derived from its bits.
inline constexpr int kOldFlystickButtons = 8;
//! Seconds in a day: `ts` restarts at midnight UTC.
inline constexpr double kSecondsPerDay = 86400.0;

//! A `6d` standard body (always tracked: DTrack lists only tracked ones).
struct Body {
  int id = 0;
  double quality = 0;  //!< 0..1; negative: not tracked
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  //!< body -> room
};

//! A Flystick from `6df` or `6df2`. Not tracked: quality < 0, position and rotation as sent (zeros).
struct Flystick {
  int id = 0;
  double quality = 0;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  int button_count = 0;
  //! Bit i = button i (0 = the front trigger). For `6df` the raw bit mask, hat/joystick bits included.
  std::uint32_t buttons = 0;
  //! Analog controllers, -1..1: [0] horizontal (left negative), [1] vertical (down negative). For `6df`
  //! derived from the joystick bits (0x20 x = -1, 0x80 x = +1, 0x10 y = -1, 0x40 y = +1), as the SDK does.
  std::vector<double> controllers;

  bool tracked() const { return quality >= 0; }
  bool pressed(int button) const { return button >= 0 && button < button_count && ((buttons >> button) & 1u) != 0; }
};

enum class FlystickFormat { old_6df, new_6df2 };

struct Frame {
  std::uint32_t frame = 0;  //!< the `fr` counter
  //! Seconds since 00:00 UTC (from `ts`, or from `ts2`); unset when neither line was sent.
  std::optional<double> time_of_day_s;
  //! From `ts2`: seconds since the Unix epoch, the microseconds, and DTrack's latency (exposure to sending).
  std::optional<std::int64_t> epoch_s;
  std::optional<std::uint32_t> epoch_us;
  std::optional<std::uint32_t> latency_us;
  std::optional<std::uint32_t> calibrated_bodies;  //!< `6dcal`
  std::vector<Body> bodies;
  std::vector<Flystick> flysticks;
  //! Which Flystick line the frame carried (for the encoder: which one to write); unset without one.
  std::optional<FlystickFormat> flystick_format;
  std::size_t skipped_lines = 0;  //!< lines with identifiers this decoder does not read

  const Body* body(int id) const;
  const Flystick* flystick(int id) const;
};

struct DecodeError {
  std::size_t line = 0;  //!< 1-based; 0 for the datagram as a whole
  std::string message;   //!< "line 4 (6d): body 2 of 3: rotation block has 7 numbers, needs 9"
};

struct DecodeResult {
  std::optional<Frame> frame;  //!< set when the datagram decoded
  DecodeError error;           //!< when it did not
  bool ok() const { return frame.has_value(); }
};

//! Decodes one datagram. Never throws for bad input (only std::bad_alloc could escape): every problem is a
//! DecodeError. A datagram over kMaxDatagramBytes, one without a leading `fr` line, or with any bad line is
//! refused as a whole.
DecodeResult decode_frame(std::string_view datagram);

//! The rotation of a matrix as sent, normalized; nullopt when it is not one within `tolerance` (R^T R = I
//! and det R = 1 to 6-decimal printing are far inside 1e-3): an all-zero matrix, a reflection, NaN.
std::optional<Eigen::Quaterniond> rotation_to_quaternion(const Eigen::Matrix3d& rotation, double tolerance = 1e-3);

struct EncodeOptions {
  //! Which timestamp line to write (when Frame::time_of_day_s is set): `ts`, or `ts2` from epoch_s/epoch_us.
  bool use_ts2 = false;
  //! Line ends: "\r\n" as DTrack is described to send, "\n" to test receivers.
  std::string line_end = "\r\n";
};

//! The datagram DTrack would send for a frame: `fr`, `ts`/`ts2`, `6dcal` (when set), `6d` (always, `6d 0`
//! when no body is tracked), the Flystick line in frame.flystick_format (when set). Millimetres with 3
//! decimals, matrix entries with 6, quality and `6df2` controllers with 3 (as in the spec's example),
//! timestamps with 6. Throws InvalidInput for a non-finite value, a Flystick whose id is not
//! its position in the list, or counts beyond the format's limits.
std::string encode_frame(const Frame& frame, const EncodeOptions& options = {});

}  // namespace scanpaint::tracking::dtrack
