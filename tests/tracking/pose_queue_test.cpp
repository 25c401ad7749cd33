// The bounded queue between a source's thread and its consumer, and sample-age statistics.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <thread>

#include "core/errors.h"
#include "tracking/pose_queue.h"
#include "tracking/sample_age.h"

namespace scanpaint::tracking {
namespace {

PoseSample numbered(int i) {
  PoseSample s;
  s.t_s = i;
  return s;
}

TEST(PoseQueue, DropsTheOldestWhenFull) {
  PoseQueue q(4);
  for (int i = 0; i < 10; ++i) q.push(numbered(i));
  EXPECT_EQ(q.size(), 4u);
  EXPECT_EQ(q.dropped(), 6u);
  std::vector<PoseSample> out;
  EXPECT_EQ(q.drain(out), 4u);
  ASSERT_EQ(out.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(out[static_cast<std::size_t>(i)].t_s, 6 + i);
  EXPECT_FALSE(q.try_pop());
  EXPECT_THROW(PoseQueue(0), InvalidInput);
}

TEST(PoseQueue, PopForWaitsForAProducer) {
  PoseQueue q(8);
  EXPECT_FALSE(q.pop_for(std::chrono::milliseconds(1)));
  std::jthread producer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    q.push(numbered(42));
  });
  const auto s = q.pop_for(std::chrono::seconds(10));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->t_s, 42);
}

TEST(PoseQueue, PushWaitLosesNothingAndStopsWhenAsked) {
  PoseQueue q(2);
  std::jthread producer([&](std::stop_token stop) {
    for (int i = 0; i < 500; ++i) {
      if (!q.push_wait(numbered(i), stop)) return;
    }
  });
  std::vector<PoseSample> got;
  while (got.size() < 500) {
    if (auto s = q.pop_for(std::chrono::seconds(10))) got.push_back(*s);
    else break;
  }
  ASSERT_EQ(got.size(), 500u);
  for (int i = 0; i < 500; ++i) EXPECT_EQ(got[static_cast<std::size_t>(i)].t_s, i);
  EXPECT_EQ(q.dropped(), 0u);

  q.push(numbered(0));
  q.push(numbered(1));
  std::stop_source stop;
  std::jthread blocked([&] { EXPECT_FALSE(q.push_wait(numbered(2), stop.get_token())); });
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  stop.request_stop();
  blocked.join();
  EXPECT_EQ(q.size(), 2u);
}

TEST(SampleAge, SummaryMatchesNearestRankPercentiles) {
  std::mt19937 rng(3);
  std::exponential_distribution<double> e(1.0);
  std::vector<double> ages;
  for (int i = 0; i < 1000; ++i) ages.push_back(e(rng));
  const auto s = summarize_ages_ms(ages);
  std::sort(ages.begin(), ages.end());
  EXPECT_EQ(s.count, 1000u);
  EXPECT_EQ(s.median_ms, ages[499]);
  EXPECT_EQ(s.p99_ms, ages[989]);
  EXPECT_EQ(s.max_ms, ages[999]);
  double sum = 0;
  for (double a : ages) sum += a;
  EXPECT_NEAR(s.mean_ms, sum / 1000, 1e-12);
  EXPECT_EQ(summarize_ages_ms({}).count, 0u);
}

TEST(SampleAge, MeterKeepsTheNewestWindow) {
  SampleAgeMeter meter(10);
  for (int i = 1; i <= 25; ++i) meter.record(std::chrono::milliseconds(i));
  const auto s = meter.summary();
  EXPECT_EQ(s.count, 10u);
  EXPECT_DOUBLE_EQ(s.max_ms, 25.0);
  EXPECT_DOUBLE_EQ(s.mean_ms, 20.5);  // 16..25
  PoseSample sample;
  const auto now = std::chrono::steady_clock::now();
  sample.received = now - std::chrono::microseconds(1500);
  EXPECT_EQ(sample_age(sample, now), std::chrono::microseconds(1500));
  meter.reset();
  EXPECT_EQ(meter.summary().count, 0u);
}

}  // namespace
}  // namespace scanpaint::tracking
