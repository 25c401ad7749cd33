#pragma once
// The bounded queue between a source's thread and its consumer (the paint engine, a recorder). When the
// consumer falls behind, the oldest sample is dropped: a painter wants the newest pose, and a bounded queue
// keeps the sample age bounded too.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <stop_token>
#include <vector>

#include "tracking/pose.h"

namespace scanpaint::tracking {

class PoseQueue {
 public:
  //! Throws InvalidInput when capacity is 0.
  explicit PoseQueue(std::size_t capacity = 1024);

  //! Adds a sample, dropping the oldest one when full. Never blocks for long, never throws.
  void push(const PoseSample& sample) noexcept;
  //! Adds a sample, waiting while the queue is full (for replay as fast as the consumer takes samples).
  //! Returns false, without adding, when stop was requested first.
  bool push_wait(const PoseSample& sample, std::stop_token stop);
  std::optional<PoseSample> try_pop();
  //! Waits up to timeout for a sample.
  std::optional<PoseSample> pop_for(std::chrono::steady_clock::duration timeout);
  //! Moves every queued sample into out (appending); returns how many.
  std::size_t drain(std::vector<PoseSample>& out);

  std::size_t size() const;
  std::size_t capacity() const { return capacity_; }
  //! Samples dropped because the queue was full.
  std::uint64_t dropped() const;

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable_any not_full_;
  std::deque<PoseSample> samples_;
  std::uint64_t dropped_ = 0;
};

}  // namespace scanpaint::tracking
