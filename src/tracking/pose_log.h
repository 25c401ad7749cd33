#pragma once
// POSES.csv: a recorded tracker session, read by `scanpaint replay` and `scanpaint calibrate-tip`.
//
//   t,x,y,z,qw,qx,qy,qz,pressed[,station][,force]
//   0.008333,12.5,-3.25,4.1,1,0,0,0,0
//
// t in seconds (never decreasing from one line to the next), the tip position in tracker units, the sensor
// orientation (w, x, y, z: sensor frame to tracker frame; the stylus points along the sensor's +X axis),
// pressed 1 while the button is held, else 0. The optional tenth column is the 1-based station of a
// multi-station log; without it every sample is station 1. The optional force column (last) is the tip force
// or analog button of devices that have one, 0 to 1 (its samples carry pose_status::kForce); without it no
// sample has a force reading. Quaternions must be
// unit within kPoseLogQuaternionTolerance and are normalized on reading.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/byte_sink.h"
#include "tracking/pose.h"

namespace scanpaint::tracking {

inline constexpr double kPoseLogQuaternionTolerance = 1e-3;

enum class OptionalColumn { automatic, always, never };
using StationColumn = OptionalColumn;

struct PoseLogWriteOptions {
  //! automatic: written when any sample is not station 1.
  OptionalColumn station_column = OptionalColumn::automatic;
  //! automatic: written when any sample has a force reading (pose_status::kForce) or a force other than 0.
  OptionalColumn force_column = OptionalColumn::automatic;
};

//! Parses POSES.csv text; `name` is used in messages only. Throws IoError naming the file and line for a bad
//! header, a wrong column count, an unparsable, infinite or NaN number, a non-unit quaternion, pressed not 0
//! or 1, a station outside 1..64, a force outside 0..1, or a time earlier than the line before. With `lines`, it receives the
//! 1-based line of each sample (blank lines are skipped, so a sample's line is not its index + 2), for
//! messages about a sample that only a later step finds unusable.
std::vector<PoseSample> parse_pose_log(std::string_view text, const std::filesystem::path& name,
                                       std::vector<std::uint64_t>* lines = nullptr);
//! Reads and parses the file; throws IoError as parse_pose_log, or when the file cannot be read.
std::vector<PoseSample> read_pose_log(const std::filesystem::path& path, std::vector<std::uint64_t>* lines = nullptr);

//! The CSV text of samples (numbers in shortest round-trip form). Throws InvalidInput for a non-finite value,
//! a station other than 1 under StationColumn::never, a force outside 0..1 (or other than 0 when its column
//! is `never`), or times that go backwards.
std::string format_pose_log(std::span<const PoseSample> samples, const PoseLogWriteOptions& options = {});
//! Writes POSES.csv atomically: on any failure an existing file at path is left as it was. Throws as
//! format_pose_log, and IoError when the file cannot be written.
void write_pose_log(std::span<const PoseSample> samples, const std::filesystem::path& path,
                    const PoseLogWriteOptions& options = {});

//! Streams samples of a live source into POSES.csv. Lines go to a temporary file beside the target as they
//! arrive; commit() makes the file appear, so an abandoned or failed recording leaves nothing behind.
//! Not thread-safe: feed it from one thread (e.g. the one that drains the source's queue).
class PoseLogRecorder {
 public:
  //! with_station_column writes the station column (needed for a multi-station recording); force_column
  //! `automatic` writes the force column when the first sample has a force reading (pose_status::kForce: a
  //! source either has a force sensor or not). Throws IoError when the temporary file cannot be created.
  explicit PoseLogRecorder(const std::filesystem::path& path, bool with_station_column = false,
                           OptionalColumn force_column = OptionalColumn::never);
  ~PoseLogRecorder();
  PoseLogRecorder(const PoseLogRecorder&) = delete;
  PoseLogRecorder& operator=(const PoseLogRecorder&) = delete;

  //! Appends one line. Throws InvalidInput for a non-finite value, a time earlier than the previous sample's,
  //! a station other than 1 without the station column, or a force outside 0..1 (other than 0 without the
  //! force column); IoError when the disk write fails.
  void append(const PoseSample& sample);
  std::size_t count() const { return count_; }
  //! Flushes and atomically renames into place. Throws IoError on failure (the target is untouched).
  void commit();

 private:
  std::unique_ptr<io::AtomicFile> file_;
  bool with_station_column_;
  OptionalColumn force_column_;
  bool with_force_column_ = false;
  bool header_written_ = false;
  void write_header();
  std::size_t count_ = 0;
  double last_t_s_ = 0;
  std::string line_;
};

}  // namespace scanpaint::tracking
