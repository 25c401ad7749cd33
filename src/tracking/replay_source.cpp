#include "tracking/replay_source.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace scanpaint::tracking {

using Clock = std::chrono::steady_clock;

ReplaySource::ReplaySource(std::vector<PoseSample> samples, ReplayConfig config)
    : PoseSource(config.queue_capacity), samples_(std::move(samples)), config_(config) {
  if (!(config_.speed >= 0) || !std::isfinite(config_.speed)) {
    throw InvalidInput("replay: speed must be a finite number >= 0, not " + std::to_string(config_.speed));
  }
}

ReplaySource::ReplaySource(const std::filesystem::path& poses_csv, ReplayConfig config)
    : ReplaySource(read_pose_log(poses_csv), config) {}

ReplaySource::~ReplaySource() { stop(); }

void ReplaySource::run(std::stop_token stop) {
  set_status(SourceStatus::running);
  if (samples_.empty()) {
    set_status(SourceStatus::finished, "the log is empty");
    return;
  }
  // Each loop's times continue after the last one's, one mean sample interval later, so that t_s never
  // goes backwards.
  const double span_s = samples_.back().t_s - samples_.front().t_s;
  const double interval_s = samples_.size() > 1 ? span_s / static_cast<double>(samples_.size() - 1) : 0.0;
  double t_offset_s = 0;
  do {
    const Clock::time_point start = Clock::now();
    const double t0 = samples_.front().t_s;
    for (const PoseSample& recorded : samples_) {
      if (config_.speed > 0) {
        const auto due = start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>((recorded.t_s - t0) / config_.speed));
        const auto wait = due - Clock::now();
        if (wait > Clock::duration::zero() && !sleep_for(stop, wait)) return;
      }
      if (stop.stop_requested()) return;
      PoseSample s = recorded;
      s.t_s += t_offset_s;
      s.received = Clock::now();
      if (config_.speed > 0) {
        publish(s);
      } else if (!publish_wait(s, stop)) {
        return;
      }
    }
    t_offset_s += span_s + interval_s;
  } while (config_.loop && !stop.stop_requested());
  set_status(SourceStatus::finished, std::to_string(samples_.size()) + " samples replayed");
}

bool ReplaySource::has_force() const {
  return std::any_of(samples_.begin(), samples_.end(),
                     [](const PoseSample& s) { return (s.status & pose_status::kForce) != 0; });
}

std::size_t record_source(PoseSource& source, PoseLogRecorder& recorder, const RecordingLimits& limits,
                          std::stop_token stop) {
  const Clock::time_point start = Clock::now();
  std::size_t recorded = 0;
  while (!stop.stop_requested()) {
    if (limits.max_samples && recorded >= limits.max_samples) break;
    if (limits.max_duration > Clock::duration::zero() && Clock::now() - start >= limits.max_duration) break;
    const SourceStatus status = source.status();
    const bool ended = status == SourceStatus::finished || status == SourceStatus::failed;
    auto sample = source.pop_for(std::chrono::milliseconds(20));
    if (!sample) {
      if (limits.until_source_ends && ended && source.queue().size() == 0) break;
      continue;
    }
    recorder.append(*sample);
    ++recorded;
  }
  return recorded;
}

}  // namespace scanpaint::tracking
