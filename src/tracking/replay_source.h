#pragma once
// A recorded session (POSES.csv) played back as a live source, and the loop that records any source.
//
//  [X] Recorded speed, scaled speed (speed 2 plays twice as fast), or as fast as the consumer takes samples
//      (speed 0: nothing is dropped, the thread waits while the queue is full).
//  [X] t_s as recorded; received stamped when each sample is delivered.
//  [X] Optional looping; status `finished` at the end.

#include <filesystem>
#include <stop_token>
#include <vector>

#include "tracking/pose_log.h"
#include "tracking/pose_source.h"

namespace scanpaint::tracking {

struct ReplayConfig {
  //! 1 = recorded speed; 0 = as fast as the consumer drains the queue.
  double speed = 1.0;
  bool loop = false;
  LengthUnit units = LengthUnit::in;
  std::size_t queue_capacity = 1024;
};

class ReplaySource final : public PoseSource {
 public:
  //! Throws InvalidInput for a negative or non-finite speed.
  ReplaySource(std::vector<PoseSample> samples, ReplayConfig config = {});
  //! Reads the log first (throws IoError as read_pose_log).
  ReplaySource(const std::filesystem::path& poses_csv, ReplayConfig config = {});
  ~ReplaySource() override;

  LengthUnit units() const override { return config_.units; }
  std::string name() const override { return "replay"; }
  //! The log had a force column.
  bool has_force() const override;

 protected:
  void run(std::stop_token stop) override;

 private:
  std::vector<PoseSample> samples_;
  ReplayConfig config_;
};

struct RecordingLimits {
  //! Stop after this many samples (0: no limit).
  std::size_t max_samples = 0;
  //! Stop after this long (zero: no limit).
  std::chrono::steady_clock::duration max_duration{};
  //! Stop when the source reports finished or failed and its queue is empty.
  bool until_source_ends = true;
};

//! Drains source into recorder until a limit is reached or stop is requested; returns samples recorded. The
//! source must be started. Samples of stations other than 1 need a recorder with the station column.
//! Throws as PoseLogRecorder::append; does not commit.
std::size_t record_source(PoseSource& source, PoseLogRecorder& recorder, const RecordingLimits& limits,
                          std::stop_token stop = {});

}  // namespace scanpaint::tracking
