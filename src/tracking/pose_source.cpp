#include "tracking/pose_source.h"

#include <exception>

#include "core/errors.h"

namespace scanpaint::tracking {

std::string_view to_string(SourceStatus status) {
  switch (status) {
    case SourceStatus::stopped:
      return "stopped";
    case SourceStatus::connecting:
      return "connecting";
    case SourceStatus::running:
      return "running";
    case SourceStatus::stalled:
      return "stalled";
    case SourceStatus::disconnected:
      return "disconnected";
    case SourceStatus::finished:
      return "finished";
    case SourceStatus::failed:
      return "failed";
  }
  return "unknown";
}

PoseSource::PoseSource(std::size_t queue_capacity) : queue_(queue_capacity) {}

PoseSource::~PoseSource() { stop(); }

void PoseSource::set_status_callback(StatusCallback callback) {
  if (thread_.joinable()) throw InvalidInput("pose source: set the status callback before start()");
  callback_ = std::move(callback);
}

void PoseSource::start() {
  if (thread_.joinable()) throw InvalidInput("pose source " + name() + " is already started");
  start_time_ = std::chrono::steady_clock::now();
  thread_ = std::jthread([this](std::stop_token stop) {
    try {
      run(stop);
    } catch (const std::exception& e) {
      set_status(SourceStatus::failed, e.what());
      return;
    } catch (...) {
      set_status(SourceStatus::failed, "unknown error");
      return;
    }
  });
}

void PoseSource::stop() noexcept {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  sleep_cv_.notify_all();
  thread_.join();
  thread_ = {};
  const SourceStatus now = status();
  if (now != SourceStatus::finished && now != SourceStatus::failed) {
    try {
      set_status(SourceStatus::stopped);
    } catch (...) {
      // Only the message string could throw (bad_alloc); the status is informational.
    }
  }
}

SourceStatus PoseSource::status() const {
  std::lock_guard lock(status_mutex_);
  return status_;
}

std::string PoseSource::status_message() const {
  std::lock_guard lock(status_mutex_);
  return message_;
}

SourceCounters PoseSource::counters() const {
  SourceCounters c;
  c.samples = counters_.samples.load();
  c.queue_dropped = queue_.dropped();
  c.malformed = counters_.malformed.load();
  c.bytes_discarded = counters_.bytes_discarded.load();
  c.resyncs = counters_.resyncs.load();
  c.device_errors = counters_.device_errors.load();
  c.disconnects = counters_.disconnects.load();
  c.reconnects = counters_.reconnects.load();
  return c;
}

std::optional<PoseSample> PoseSource::try_pop() {
  auto s = queue_.try_pop();
  if (s) ages_.record(*s, std::chrono::steady_clock::now());
  return s;
}

std::optional<PoseSample> PoseSource::pop_for(std::chrono::steady_clock::duration timeout) {
  auto s = queue_.pop_for(timeout);
  if (s) ages_.record(*s, std::chrono::steady_clock::now());
  return s;
}

std::size_t PoseSource::drain(std::vector<PoseSample>& out) {
  const std::size_t first = out.size();
  const std::size_t n = queue_.drain(out);
  const auto now = std::chrono::steady_clock::now();
  for (std::size_t i = first; i < out.size(); ++i) ages_.record(out[i], now);
  return n;
}

void PoseSource::publish(const PoseSample& sample) {
  queue_.push(sample);
  counters_.samples.fetch_add(1);
}

bool PoseSource::publish_wait(const PoseSample& sample, std::stop_token stop) {
  if (!queue_.push_wait(sample, stop)) return false;
  counters_.samples.fetch_add(1);
  return true;
}

void PoseSource::set_status(SourceStatus status, std::string message) {
  {
    std::lock_guard lock(status_mutex_);
    if (status == status_ && message == message_) return;
    status_ = status;
    message_ = message;
  }
  if (!callback_) return;
  try {
    callback_(status, message);
  } catch (...) {
    // A callback's failure must not take the tracker thread down with it.
  }
}

bool PoseSource::sleep_for(std::stop_token stop, std::chrono::steady_clock::duration duration) {
  std::unique_lock lock(sleep_mutex_);
  sleep_cv_.wait_for(lock, stop, duration, [] { return false; });
  return !stop.stop_requested();
}

double PoseSource::seconds_since_start(std::chrono::steady_clock::time_point t) const {
  return std::chrono::duration<double>(t - start_time_).count();
}

}  // namespace scanpaint::tracking
