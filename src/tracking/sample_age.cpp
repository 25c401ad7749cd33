#include "tracking/sample_age.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/errors.h"

namespace scanpaint::tracking {

SampleAgeMeter::SampleAgeMeter(std::size_t window) : window_(window) {
  if (window == 0) throw InvalidInput("sample age meter: window must be at least 1");
  ages_ms_.reserve(window);
}

void SampleAgeMeter::record(std::chrono::steady_clock::duration age) {
  const double ms = std::chrono::duration<double, std::milli>(age).count();
  std::lock_guard lock(mutex_);
  if (ages_ms_.size() < window_) {
    ages_ms_.push_back(ms);
  } else {
    ages_ms_[next_] = ms;
    next_ = (next_ + 1) % window_;
  }
}

SampleAgeSummary SampleAgeMeter::summary() const {
  std::vector<double> copy;
  {
    std::lock_guard lock(mutex_);
    copy = ages_ms_;
  }
  return summarize_ages_ms(std::move(copy));
}

void SampleAgeMeter::reset() {
  std::lock_guard lock(mutex_);
  ages_ms_.clear();
  next_ = 0;
}

SampleAgeSummary summarize_ages_ms(std::vector<double> ages_ms) {
  SampleAgeSummary s;
  s.count = ages_ms.size();
  if (ages_ms.empty()) return s;
  std::sort(ages_ms.begin(), ages_ms.end());
  auto rank = [&](double p) {
    // Nearest rank: the smallest value with at least p of the values at or below it.
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(ages_ms.size())));
    return ages_ms[std::clamp<std::size_t>(k, 1, ages_ms.size()) - 1];
  };
  s.mean_ms = std::accumulate(ages_ms.begin(), ages_ms.end(), 0.0) / static_cast<double>(ages_ms.size());
  s.median_ms = rank(0.5);
  s.p99_ms = rank(0.99);
  s.max_ms = ages_ms.back();
  return s;
}

}  // namespace scanpaint::tracking
