#include "registration/horn.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <limits>
#include <random>

#include "core/errors.h"

namespace scanpaint::registration {
namespace {

struct PointSets {
  Similarity truth;
  std::vector<Vec3d> from, to;
};

PointSets random_sets(std::mt19937_64& rng, std::size_t n, double noise) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> log_scale(-4.0, 4.0);
  PointSets s;
  s.truth.scale = std::exp(log_scale(rng));
  s.truth.rotation =
      Eigen::Quaterniond(Eigen::Vector4d(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
  s.truth.translation = 30.0 * Vec3d(normal(rng), normal(rng), normal(rng));
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3d p = 5.0 * Vec3d(normal(rng), normal(rng), normal(rng)) + Vec3d(10, -4, 2);
    s.from.push_back(p);
    s.to.push_back(s.truth.apply(p) + noise * s.truth.scale * Vec3d(normal(rng), normal(rng), normal(rng)));
  }
  return s;
}

Eigen::Matrix4d umeyama_of(const std::vector<Vec3d>& from, const std::vector<Vec3d>& to, bool with_scale) {
  Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
  for (std::size_t i = 0; i < from.size(); ++i) {
    a.col(static_cast<Eigen::Index>(i)) = from[i];
    b.col(static_cast<Eigen::Index>(i)) = to[i];
  }
  return Eigen::umeyama(a, b, with_scale);
}

TEST(Horn, MatchesEigenUmeyamaOnRandomSimilarities) {
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 3 + static_cast<std::size_t>(trial % 40);
    const double noise = trial % 2 == 0 ? 0.0 : 0.05;
    const PointSets s = random_sets(rng, n, noise);
    const Similarity horn = horn_similarity(s.from, s.to);
    const Eigen::Matrix4d reference = umeyama_of(s.from, s.to, true);
    const Eigen::Matrix4d ours = horn.matrix();
    const double magnitude = reference.cwiseAbs().maxCoeff();
    EXPECT_LT((ours - reference).cwiseAbs().maxCoeff(), 1e-9 * magnitude) << "trial " << trial << ", n " << n;
    if (noise == 0.0) {
      EXPECT_NEAR(horn.scale, s.truth.scale, 1e-10 * s.truth.scale);
      EXPECT_LT(horn.rotation.angularDistance(s.truth.rotation), 1e-9);
    }
  }
}

TEST(Horn, RigidMatchesUmeyamaWithoutScale) {
  std::mt19937_64 rng(43);
  for (int trial = 0; trial < 50; ++trial) {
    const PointSets s = random_sets(rng, 12, 0.05);
    const Similarity horn = horn_similarity(s.from, s.to, {}, HornOptions{false});
    EXPECT_DOUBLE_EQ(horn.scale, 1.0);
    const Eigen::Matrix4d reference = umeyama_of(s.from, s.to, false);
    EXPECT_LT((horn.matrix() - reference).cwiseAbs().maxCoeff(), 1e-9 * reference.cwiseAbs().maxCoeff());
  }
}

TEST(Horn, IntegerWeightsEqualRepeatedPairs) {
  std::mt19937_64 rng(44);
  const PointSets s = random_sets(rng, 10, 0.1);
  std::vector<double> weights;
  std::vector<Vec3d> from, to;
  for (std::size_t i = 0; i < s.from.size(); ++i) {
    const int w = 1 + static_cast<int>(i % 4);
    weights.push_back(w);
    for (int k = 0; k < w; ++k) {
      from.push_back(s.from[i]);
      to.push_back(s.to[i]);
    }
  }
  const Eigen::Matrix4d weighted = horn_similarity(s.from, s.to, weights).matrix();
  const Eigen::Matrix4d repeated = umeyama_of(from, to, true);
  EXPECT_LT((weighted - repeated).cwiseAbs().maxCoeff(), 1e-9 * repeated.cwiseAbs().maxCoeff());
}

TEST(Horn, ZeroWeightsIgnorePairs) {
  std::mt19937_64 rng(45);
  PointSets s = random_sets(rng, 6, 0.0);
  s.to[5] += Vec3d(100, 100, 100);  // an outlier with weight zero
  const std::vector<double> weights{1, 1, 1, 1, 1, 0};
  const Similarity horn = horn_similarity(s.from, s.to, weights);
  EXPECT_LT(horn.rotation.angularDistance(s.truth.rotation), 1e-9);
  EXPECT_NEAR(horn.scale, s.truth.scale, 1e-9 * s.truth.scale);
}

TEST(Horn, DegenerateInputsAreRejected) {
  const std::vector<Vec3d> three{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<Vec3d> two{{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(horn_similarity(two, two), InvalidInput);
  EXPECT_THROW(horn_similarity(three, two), InvalidInput);

  const std::vector<Vec3d> spread{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<Vec3d> coincident{{1, 2, 3}, {1, 2, 3}, {1, 2, 3}, {1, 2, 3}};
  EXPECT_THROW(horn_similarity(coincident, spread), InvalidInput);
  EXPECT_THROW(horn_similarity(spread, coincident), InvalidInput);

  const std::vector<Vec3d> collinear{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {5, 5, 5}};
  try {
    horn_similarity(collinear, collinear);
    ADD_FAILURE() << "collinear pairs accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
  EXPECT_THROW(horn_similarity(spread, collinear), InvalidInput);

  std::vector<Vec3d> with_nan = spread;
  with_nan[2].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(horn_similarity(with_nan, spread), InvalidInput);
  with_nan[2].y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(horn_similarity(spread, with_nan), InvalidInput);

  EXPECT_THROW(horn_similarity(spread, spread, std::vector<double>{0, 0, 0, 0}), InvalidInput);
  EXPECT_THROW(horn_similarity(spread, spread, std::vector<double>{1, 1, 0, 0}), InvalidInput) << "two effective pairs";
  EXPECT_THROW(horn_similarity(spread, spread, std::vector<double>{1, 1, -1, 1}), InvalidInput);
  EXPECT_THROW(horn_similarity(spread, spread, std::vector<double>{1, 1, 1}), InvalidInput);
  EXPECT_THROW(horn_similarity(spread, spread, std::vector<double>{1, 1, 1, std::numeric_limits<double>::quiet_NaN()}),
               InvalidInput);
}

TEST(RoughAlignment, ScaleFromSpreadAndCentroidsAligned) {
  std::mt19937_64 rng(46);
  const PointSets s = random_sets(rng, 8, 0.0);
  const Similarity rough = rough_alignment(s.from, s.to);
  EXPECT_NEAR(rough.scale, s.truth.scale, 1e-10 * s.truth.scale) << "spreads scale exactly under a similarity";
  EXPECT_LT(rough.rotation.angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
  Vec3d from_centroid = Vec3d::Zero(), to_centroid = Vec3d::Zero();
  for (std::size_t i = 0; i < s.from.size(); ++i) {
    from_centroid += s.from[i] / 8.0;
    to_centroid += s.to[i] / 8.0;
  }
  EXPECT_LT((rough.apply(from_centroid) - to_centroid).norm(), 1e-9 * to_centroid.norm());
  // A given orientation is kept.
  const Similarity oriented = rough_alignment(s.from, s.to, {}, s.truth.rotation);
  EXPECT_LT((oriented.matrix() - s.truth.matrix()).cwiseAbs().maxCoeff(),
            1e-8 * s.truth.matrix().cwiseAbs().maxCoeff());
  // Collinear pairs still give a scale; coincident ones do not.
  const std::vector<Vec3d> line{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const std::vector<Vec3d> line2{{0, 0, 0}, {0, 3, 0}, {0, 6, 0}};
  EXPECT_NEAR(rough_alignment(line, line2).scale, 3.0, 1e-12);
  const std::vector<Vec3d> same{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  EXPECT_THROW(rough_alignment(same, line), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::registration
