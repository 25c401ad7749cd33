#include "registration/sample_screening.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "bunny_fixture.h"
#include "core/errors.h"
#include "core/sampling.h"
#include "support/test_meshes.h"
#include "synthetic_case.h"

namespace scanpaint::registration {
namespace {

const test::SyntheticCase& bunny_case() {
  static const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(41), 41);
  return c;
}

// The kept samples must be exactly the clean ones, in their order: compared element by element.
void expect_kept_exactly(const ScreenedSamples& s, const std::vector<Vec3d>& clean) {
  ASSERT_EQ(s.kept.size(), clean.size());
  for (std::size_t i = 0; i < clean.size(); ++i) ASSERT_EQ(s.kept[i], clean[i]) << i;
}

TEST(SampleScreening, CleanSamplesAreAllKept) {
  const ScreenedSamples s = screen_samples(bunny_case().samples_tracker);
  EXPECT_EQ(s.rejected(), 0u);
  EXPECT_TRUE(s.warnings.empty());
  expect_kept_exactly(s, bunny_case().samples_tracker);
  for (std::size_t i = 0; i < s.kept_index.size(); ++i) EXPECT_EQ(s.kept_index[i], i);
}

TEST(SampleScreening, NonFiniteSamplesAreLeftOutAndCounted) {
  std::vector<Vec3d> samples = bunny_case().samples_tracker;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  samples.insert(samples.begin() + 10, Vec3d(nan, 0, 0));
  samples.insert(samples.begin() + 500, Vec3d(1, inf, 2));
  samples.push_back(Vec3d(-inf, -inf, nan));
  const ScreenedSamples s = screen_samples(samples);
  EXPECT_EQ(s.rejected_non_finite, 3u);
  EXPECT_EQ(s.rejected_far, 0u);
  expect_kept_exactly(s, bunny_case().samples_tracker);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("3 of 3003"), std::string::npos) << s.warnings[0];
}

// The cases and every magnitude between: 1% of the samples (30), one at 1e30, ten at 1e6, and a
// glitch repeated at one position, at 10 in (the bunny is about 6 in wide) up to 1e30 in.
TEST(SampleScreening, WildSamplesAtAnyDistanceAreLeftOut) {
  const std::vector<Vec3d>& clean = bunny_case().samples_tracker;
  struct Case {
    std::size_t count;
    double distance;
  };
  for (const Case c : {Case{1, 1e30}, Case{10, 1e6}, Case{30, 10.0}, Case{30, 100.0}, Case{30, 1e3}, Case{30, 1e6},
                       Case{30, 1e12}, Case{30, 1e30}, Case{30, 1e300}}) {
    std::vector<Vec3d> samples = clean;
    const std::vector<std::size_t> where = test::add_wild_samples(samples, c.count, c.distance, 7);
    const ScreenedSamples s = screen_samples(samples);
    EXPECT_EQ(s.rejected_far, c.count) << c.count << " at " << c.distance;
    expect_kept_exactly(s, clean);
    for (const std::size_t k : s.kept_index) {
      EXPECT_EQ(std::count(where.begin(), where.end(), k), 0) << "kept wild sample " << k;
    }
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_NE(s.warnings[0].find("far from every other"), std::string::npos) << s.warnings[0];
  }
  // The same glitch reported ten times: a cluster, but far from every good sample.
  std::vector<Vec3d> samples = clean;
  for (int i = 0; i < 10; ++i) samples.insert(samples.begin() + 100 * i, Vec3d(1e6, -1e6, 3));
  const ScreenedSamples s = screen_samples(samples);
  EXPECT_EQ(s.rejected_far, 10u);
  expect_kept_exactly(s, clean);
}

TEST(SampleScreening, MixedMagnitudesAreLeftOutTogether) {
  std::vector<Vec3d> samples = bunny_case().samples_tracker;
  test::add_wild_samples(samples, 10, 12.0, 1);
  test::add_wild_samples(samples, 10, 1e5, 2);
  test::add_wild_samples(samples, 10, 1e30, 3);
  const ScreenedSamples s = screen_samples(samples);
  EXPECT_EQ(s.rejected_far, 30u);
  expect_kept_exactly(s, bunny_case().samples_tracker);
}

// Legitimate samples that are unevenly spread must all be kept: a dense patch at one end of a long stroke
// (the median sits in the patch, the stroke reaches 40 times farther), and an object in two parts with
// 40% of the samples on the far part.
TEST(SampleScreening, UnevenButConnectedSamplesAreKept) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Vec3d> stroke;
  for (int i = 0; i < 900; ++i) stroke.emplace_back(unit(rng), unit(rng), unit(rng));
  for (int i = 0; i < 100; ++i) stroke.emplace_back(1.0 + 0.4 * i, 0.1 * unit(rng), 0.1 * unit(rng));
  EXPECT_EQ(screen_samples(stroke).rejected(), 0u);

  std::vector<Vec3d> two_parts;
  for (int i = 0; i < 600; ++i) two_parts.emplace_back(unit(rng), unit(rng), unit(rng));
  for (int i = 0; i < 400; ++i) two_parts.emplace_back(50 + unit(rng), unit(rng), unit(rng));
  EXPECT_EQ(screen_samples(two_parts).rejected(), 0u);
}

TEST(SampleScreening, TinyAndEmptyInputs) {
  EXPECT_TRUE(screen_samples({}).kept.empty());
  const std::vector<Vec3d> three{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_EQ(screen_samples(three).kept.size(), 3u);
  const std::vector<Vec3d> same(20, Vec3d(1, 2, 3));
  EXPECT_EQ(screen_samples(same).kept.size(), 20u);
}

// Closed forms: a box of sides a, b, c sampled on a regular grid has RMS extents a/sqrt(12)... (uniform);
// here the eight corners of an a x b x c box, whose RMS extents are exactly a/2, b/2, c/2.
TEST(SampleScreening, SpreadAndShape) {
  std::vector<Vec3d> corners;
  for (int i = 0; i < 8; ++i) corners.emplace_back(i & 1 ? 3.0 : -3.0, i & 2 ? 2.0 : -2.0, i & 4 ? 0.5 : -0.5);
  Eigen::Quaterniond turn(Eigen::AngleAxisd(0.9, Vec3d(1, 2, -1).normalized()));
  for (Vec3d& p : corners) p = turn * p + Vec3d(100, -40, 7);
  const Vec3d spread = sample_spread(corners);
  EXPECT_NEAR(spread[0], 3.0, 1e-9);
  EXPECT_NEAR(spread[1], 2.0, 1e-9);
  EXPECT_NEAR(spread[2], 0.5, 1e-9);
  EXPECT_EQ(classify_samples(corners, 0.0), SampleShape::volume);
  // Thinner than 1% of the extent: a plane; thinner than the noise floor: a plane too.
  EXPECT_EQ(classify_samples(corners, 0.0, 0.2), SampleShape::plane);
  EXPECT_EQ(classify_samples(corners, 0.6), SampleShape::plane);
  EXPECT_EQ(classify_samples(corners, 2.5), SampleShape::line);
  EXPECT_EQ(classify_samples(corners, 3.5), SampleShape::point);

  const std::vector<Vec3d> one_point(50, Vec3d(1e3, 2e3, -5e2));
  EXPECT_EQ(classify_samples(one_point, 0.0), SampleShape::point);
  std::vector<Vec3d> line, plane;
  for (int i = 0; i < 50; ++i) {
    line.push_back(Vec3d(1, 2, 3) + i * Vec3d(0.3, -0.1, 0.7));
    plane.push_back(Vec3d(1, 2, 3) + (i % 7) * Vec3d(0.3, -0.1, 0.7) + (i / 7) * Vec3d(1, 1, 0));
  }
  EXPECT_EQ(classify_samples(line, 0.0), SampleShape::line);
  EXPECT_EQ(classify_samples(plane, 0.0), SampleShape::plane);
}

TEST(SampleScreening, DegenerateSamplesAreRefusedByName) {
  const auto expect_refused = [](const std::vector<Vec3d>& samples, bool planar, const std::string& needle) {
    try {
      require_spread_samples(samples, 10, planar, 0.0, "automatic alignment");
      ADD_FAILURE() << "accepted; expected " << needle;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("automatic alignment"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_refused({}, true, "at least 10 samples, got 0");
  expect_refused(std::vector<Vec3d>(30, Vec3d(4, 5, 6)), true, "one point");
  std::vector<Vec3d> line, plane, volume;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const double a = normal(rng), b = normal(rng), c = normal(rng);
    line.push_back(Vec3d(a, 2 * a, -a));
    plane.push_back(Vec3d(a, b, 0.001 * c));  // 0.1% thick
    volume.push_back(Vec3d(a, b, 0.2 * c));
  }
  expect_refused(line, true, "on a line");
  expect_refused(line, false, "on a line");
  expect_refused(plane, true, "in a plane");
  EXPECT_NO_THROW(require_spread_samples(plane, 10, false, 0.0, "ICP"));
  EXPECT_NO_THROW(require_spread_samples(volume, 10, true, 0.0, "automatic alignment"));
}

}  // namespace
}  // namespace scanpaint::registration
