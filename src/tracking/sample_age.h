#pragma once
// Sample age: how old a pose is when the paint engine gets it. Measured on the host from PoseSample::received
// (the moment the last byte of the sample arrived) to the moment it is taken from the queue; the device's
// own latency before that (the Fastrak's ~4 ms, plus the wire time of the record) is a separate estimate
// each source gives (PoseSource::estimated_device_latency).

#include <chrono>
#include <cstddef>
#include <mutex>
#include <vector>

#include "tracking/pose.h"

namespace scanpaint::tracking {

struct SampleAgeSummary {
  std::size_t count = 0;  //!< ages in the window
  double mean_ms = 0;
  double median_ms = 0;
  double p99_ms = 0;
  double max_ms = 0;
};

//! The age of a sample at `now`.
inline std::chrono::steady_clock::duration sample_age(const PoseSample& sample,
                                                      std::chrono::steady_clock::time_point now) {
  return now - sample.received;
}

//! Keeps the last `window` ages; thread-safe.
class SampleAgeMeter {
 public:
  //! Throws InvalidInput when window is 0.
  explicit SampleAgeMeter(std::size_t window = 4096);
  void record(std::chrono::steady_clock::duration age);
  void record(const PoseSample& sample, std::chrono::steady_clock::time_point now) {
    record(sample_age(sample, now));
  }
  //! Statistics over the window (all zero when nothing was recorded).
  SampleAgeSummary summary() const;
  void reset();

 private:
  mutable std::mutex mutex_;
  std::vector<double> ages_ms_;
  std::size_t next_ = 0;
  std::size_t window_;
};

//! Statistics of a set of ages in milliseconds (nearest-rank percentiles); used by the meter and benchmarks.
SampleAgeSummary summarize_ages_ms(std::vector<double> ages_ms);

}  // namespace scanpaint::tracking
