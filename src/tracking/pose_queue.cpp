#include "tracking/pose_queue.h"

#include "core/errors.h"

namespace scanpaint::tracking {

PoseQueue::PoseQueue(std::size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw InvalidInput("pose queue: capacity must be at least 1");
}

void PoseQueue::push(const PoseSample& sample) noexcept {
  {
    std::lock_guard lock(mutex_);
    if (samples_.size() >= capacity_) {
      samples_.pop_front();
      ++dropped_;
    }
    // push_back throws only bad_alloc; under noexcept that ends the process, the right end for a tracker
    // thread out of memory.
    samples_.push_back(sample);
  }
  not_empty_.notify_one();
}

bool PoseQueue::push_wait(const PoseSample& sample, std::stop_token stop) {
  {
    std::unique_lock lock(mutex_);
    if (!not_full_.wait(lock, stop, [&] { return samples_.size() < capacity_; })) return false;
    samples_.push_back(sample);
  }
  not_empty_.notify_one();
  return true;
}

std::optional<PoseSample> PoseQueue::try_pop() {
  std::optional<PoseSample> s;
  {
    std::lock_guard lock(mutex_);
    if (samples_.empty()) return std::nullopt;
    s = samples_.front();
    samples_.pop_front();
  }
  not_full_.notify_one();
  return s;
}

std::optional<PoseSample> PoseQueue::pop_for(std::chrono::steady_clock::duration timeout) {
  std::optional<PoseSample> s;
  {
    std::unique_lock lock(mutex_);
    if (!not_empty_.wait_for(lock, timeout, [&] { return !samples_.empty(); })) return std::nullopt;
    s = samples_.front();
    samples_.pop_front();
  }
  not_full_.notify_one();
  return s;
}

std::size_t PoseQueue::drain(std::vector<PoseSample>& out) {
  std::size_t n = 0;
  {
    std::lock_guard lock(mutex_);
    n = samples_.size();
    out.insert(out.end(), samples_.begin(), samples_.end());
    samples_.clear();
  }
  not_full_.notify_all();
  return n;
}

std::size_t PoseQueue::size() const {
  std::lock_guard lock(mutex_);
  return samples_.size();
}

std::uint64_t PoseQueue::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

}  // namespace scanpaint::tracking
