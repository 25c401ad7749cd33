#include "core/transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/errors.h"

namespace scanpaint {
namespace {

Similarity random_similarity(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> log_scale(-3.0, 3.0);
  Similarity s;
  s.scale = std::exp(log_scale(rng));
  s.rotation = Eigen::Quaterniond(Eigen::Vector4d(unit(rng), unit(rng), unit(rng), unit(rng)).normalized());
  s.translation = 50.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  return s;
}

TEST(Similarity, FromMatrixRecoversScaleRotationTranslation) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const Similarity s = random_similarity(rng);
    const Similarity back = Similarity::from_matrix(s.matrix());
    EXPECT_NEAR(back.scale, s.scale, 1e-12 * s.scale);
    EXPECT_LT(back.rotation.angularDistance(s.rotation), 1e-9);
    EXPECT_LT((back.translation - s.translation).norm(), 1e-9);
    const Eigen::Vector3d p(0.3, -2.0, 5.0);
    EXPECT_LT((back.apply(p) - s.apply(p)).norm(), 1e-9 * (1.0 + s.apply(p).norm()));
  }
}

TEST(Similarity, MatrixAppliesLikeApply) {
  std::mt19937 rng(11);
  const Similarity s = random_similarity(rng);
  const Eigen::Vector3d p(1.5, 2.5, -0.5);
  const Eigen::Vector4d h = s.matrix() * p.homogeneous();
  EXPECT_LT((h.head<3>() - s.apply(p)).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(h.w(), 1.0);
}

TEST(Similarity, InverseAndCompositionMatchMatrices) {
  std::mt19937 rng(13);
  const Similarity a = random_similarity(rng);
  const Similarity b = random_similarity(rng);
  const Eigen::Matrix4d ab = a.matrix() * b.matrix();
  EXPECT_LT(((a * b).matrix() - ab).cwiseAbs().maxCoeff(), 1e-9 * ab.cwiseAbs().maxCoeff());
  const Eigen::Matrix4d identity = a.matrix() * a.inverse().matrix();
  EXPECT_LT((identity - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Similarity, FromMatrixAcceptsSmallRoundingWithinTolerance) {
  Similarity s;
  s.scale = 2.0;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  Eigen::Matrix4d m = s.matrix();
  m(0, 1) += 1e-8;
  EXPECT_NO_THROW(Similarity::from_matrix(m));
  EXPECT_THROW(Similarity::from_matrix(m, 1e-10), InvalidInput);
}

TEST(Similarity, FromMatrixRejectsNonSimilarities) {
  const Eigen::Matrix4d identity = Eigen::Matrix4d::Identity();

  Eigen::Matrix4d shear = identity;
  shear(0, 1) = 0.2;
  EXPECT_THROW(Similarity::from_matrix(shear), InvalidInput);

  Eigen::Matrix4d anisotropic = identity;
  anisotropic(2, 2) = 1.5;
  EXPECT_THROW(Similarity::from_matrix(anisotropic), InvalidInput);

  Eigen::Matrix4d reflection = identity;
  reflection(1, 1) = -1.0;
  EXPECT_THROW(Similarity::from_matrix(reflection), InvalidInput);

  Eigen::Matrix4d singular = identity;
  singular.topLeftCorner<3, 3>().setZero();
  EXPECT_THROW(Similarity::from_matrix(singular), InvalidInput);

  Eigen::Matrix4d projective = identity;
  projective(3, 0) = 0.1;
  EXPECT_THROW(Similarity::from_matrix(projective), InvalidInput);

  Eigen::Matrix4d not_finite = identity;
  not_finite(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Similarity::from_matrix(not_finite), InvalidInput);
  not_finite(0, 3) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Similarity::from_matrix(not_finite), InvalidInput);
}

}  // namespace
}  // namespace scanpaint
