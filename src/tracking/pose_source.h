#pragma once
// The pose-source interface. Each source runs one thread that reads its device (serial port, socket, file)
// and delivers timestamped samples to a bounded queue. Errors and disconnects become status values and a
// callback, in the manner of Embree's per-device error code: nothing thrown inside the thread escapes it
// (an unexpected exception ends the thread with status `failed` and its message).
//
// Consumers take samples with try_pop/pop_for/drain, which also measure each sample's age (see
// sample_age.h).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/units.h"
#include "tracking/pose.h"
#include "tracking/pose_queue.h"
#include "tracking/sample_age.h"

namespace scanpaint::tracking {

enum class SourceStatus {
  stopped,       //!< not started, or stopped by the owner
  connecting,    //!< opening the device / initializing it
  running,       //!< delivering samples
  stalled,       //!< connected, but no sample for longer than allowed; re-initializing
  disconnected,  //!< the device went away (EOF, EIO) or cannot be opened; retrying with back-off
  finished,      //!< a finite source (replay) delivered everything
  failed,        //!< gave up: a configuration the device rejects, or an unexpected error
};
std::string_view to_string(SourceStatus status);

struct SourceCounters {
  std::uint64_t samples = 0;          //!< delivered to the queue
  std::uint64_t queue_dropped = 0;    //!< oldest samples dropped because the consumer fell behind
  std::uint64_t malformed = 0;        //!< records or datagrams rejected
  std::uint64_t bytes_discarded = 0;  //!< garbage skipped while resynchronizing
  std::uint64_t resyncs = 0;          //!< times synchronization was lost and found again
  std::uint64_t device_errors = 0;    //!< samples carrying a device error code
  std::uint64_t disconnects = 0;
  std::uint64_t reconnects = 0;
};

//! Called from the source's thread on every status change; must not block for long. Exceptions it throws
//! are caught and ignored.
using StatusCallback = std::function<void(SourceStatus status, std::string_view message)>;

class PoseSource {
 public:
  virtual ~PoseSource();
  PoseSource(const PoseSource&) = delete;
  PoseSource& operator=(const PoseSource&) = delete;

  //! Must be set before start().
  void set_status_callback(StatusCallback callback);
  //! Starts the thread. Throws InvalidInput when already started.
  void start();
  //! Requests the thread to stop and joins it; status becomes `stopped` (unless finished or failed).
  //! Idempotent, never throws.
  void stop() noexcept;
  bool started() const { return thread_.joinable(); }

  SourceStatus status() const;
  std::string status_message() const;
  SourceCounters counters() const;

  std::optional<PoseSample> try_pop();
  std::optional<PoseSample> pop_for(std::chrono::steady_clock::duration timeout);
  std::size_t drain(std::vector<PoseSample>& out);
  //! Ages of the samples taken so far (received → taken from the queue).
  SampleAgeSummary age_summary() const { return ages_.summary(); }
  PoseQueue& queue() { return queue_; }

  //! Units of PoseSample::position.
  virtual LengthUnit units() const = 0;
  //! A short name for messages ("fastrak /dev/ttyUSB0", "opentrack udp 127.0.0.1:4242").
  virtual std::string name() const = 0;
  //! Its stylus samples carry force readings (pose_status::kForce): a force-sensing tip or an analog button.
  virtual bool has_force() const { return false; }
  //! What happens before PoseSample::received: the device's latency and the wire time of a record.
  virtual std::chrono::nanoseconds estimated_device_latency() const { return std::chrono::nanoseconds{0}; }

 protected:
  explicit PoseSource(std::size_t queue_capacity);
  //! The thread body. It may throw; the base catches everything and reports `failed`. Final classes must
  //! call stop() in their destructors, before their members go away.
  virtual void run(std::stop_token stop) = 0;

  void publish(const PoseSample& sample);
  //! Waits while the queue is full (replay); false when stopped first.
  bool publish_wait(const PoseSample& sample, std::stop_token stop);
  //! Records the status and calls the callback (only when status or message changed).
  void set_status(SourceStatus status, std::string message = {});
  //! Sleeps, waking early when stop is requested; returns false if it was.
  bool sleep_for(std::stop_token stop, std::chrono::steady_clock::duration duration);
  //! Seconds from start() to t, for PoseSample::t_s.
  double seconds_since_start(std::chrono::steady_clock::time_point t) const;

  struct AtomicCounters {
    std::atomic<std::uint64_t> samples{0}, malformed{0}, bytes_discarded{0}, resyncs{0}, device_errors{0},
        disconnects{0}, reconnects{0};
  };
  AtomicCounters counters_;

 private:
  PoseQueue queue_;
  SampleAgeMeter ages_;
  StatusCallback callback_;
  mutable std::mutex status_mutex_;
  SourceStatus status_ = SourceStatus::stopped;
  std::string message_;
  std::mutex sleep_mutex_;
  std::condition_variable_any sleep_cv_;
  std::chrono::steady_clock::time_point start_time_{};
  std::jthread thread_;
};

}  // namespace scanpaint::tracking
