#include "registration/icp.h"

#include <gtest/gtest.h>

#include <random>

#include "bunny_fixture.h"
#include "core/errors.h"
#include "core/sampling.h"
#include "registration/horn.h"
#include "support/test_meshes.h"
#include "synthetic_case.h"

namespace scanpaint::registration {
namespace {

Similarity from_pairs(const test::SyntheticCase& c) {
  std::vector<Vec3d> tracker, mesh;
  for (const CorrespondencePair& p : c.pairs) {
    tracker.push_back(p.tracker);
    mesh.push_back(p.mesh);
  }
  return horn_similarity(tracker, mesh);
}

TEST(Icp, PairsThenIcpMeetTheIssueTolerances) {
  const Registrar registrar(test::registration_bunny());
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(seed), seed);
    const Similarity initial = from_pairs(c);
    const test::RegistrationError before = test::registration_error(c, initial);
    const IcpResult r = registrar.icp(c.samples_tracker, initial);
    const test::RegistrationError e = test::registration_error(c, r.mesh_from_tracker);
    EXPECT_TRUE(test::within_tolerance(e))
        << "seed " << seed << ": rotation " << e.rotation_deg << " deg, scale " << e.scale_relative << ", displacement "
        << e.mean_displacement_relative << " (from pairs alone: " << before.rotation_deg << " deg, "
        << before.mean_displacement_relative << ")";
    EXPECT_TRUE(r.converged);
    EXPECT_GT(r.iterations, 0);
    // The normal component of the noise (0.03 / sqrt(3) in per axis), the lifted samples rejected.
    EXPECT_GT(r.rms, 0.012);
    EXPECT_LT(r.rms, 0.022);
    EXPECT_GT(r.inlier_fraction, 0.95);
    EXPECT_LT(r.inlier_fraction, 0.985) << "the 2% lifted samples are outliers";
    EXPECT_NEAR(r.rms_mesh, r.rms * r.mesh_from_tracker.scale, 1e-12);
  }
}

TEST(Icp, PointToPointAlsoConverges) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(11), 11);
  IcpOptions options;
  options.metric = IcpMetric::point_to_point;
  options.convergence.max_iterations = 300;
  const IcpResult r = registrar.icp(c.samples_tracker, from_pairs(c), options);
  const test::RegistrationError e = test::registration_error(c, r.mesh_from_tracker);
  EXPECT_LT(e.rotation_deg, 0.2);
  EXPECT_LT(e.scale_relative, 0.004);
  EXPECT_LT(e.mean_displacement_relative, 0.0014);
}

TEST(Icp, RobustWeightingKeepsLiftedSamplesFromBiasing) {
  const Registrar registrar(test::registration_bunny());
  test::SyntheticOptions heavy;
  heavy.lifted_fraction = 0.2;  // far more than the test case: the difference must be plain
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(12), 12, heavy);
  const IcpResult robust = registrar.icp(c.samples_tracker, from_pairs(c));
  IcpOptions plain;
  plain.robust_cutoff = 1e9;  // every sample counts fully: ordinary least squares
  const IcpResult naive = registrar.icp(c.samples_tracker, from_pairs(c), plain);
  const auto e_robust = test::registration_error(c, robust.mesh_from_tracker);
  const auto e_naive = test::registration_error(c, naive.mesh_from_tracker);
  EXPECT_TRUE(test::within_tolerance(e_robust)) << e_robust.rotation_deg << " " << e_robust.mean_displacement_relative;
  EXPECT_GT(e_naive.mean_displacement_relative, 3 * e_robust.mean_displacement_relative);
  EXPECT_NEAR(robust.inlier_fraction, 0.8, 0.02);
}

TEST(Icp, ExactSamplesConvergeToTheTruth) {
  const Mesh sphere_like = test::icosphere(3);
  Mesh ellipsoid = sphere_like;
  for (Vec3f& p : ellipsoid.positions) p = p.cwiseProduct(Vec3f(3.0f, 2.0f, 1.0f));
  const Registrar registrar(ellipsoid);
  Similarity truth;
  truth.scale = 2.5;
  truth.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3d(1, 2, 3).normalized()));
  truth.translation = Vec3d(4, -5, 6);
  const Similarity tracker_from_mesh = truth.inverse();
  std::vector<Vec3d> samples;
  for (const Vec3f& p : ellipsoid.positions) samples.push_back(tracker_from_mesh.apply(p.cast<double>()));
  Similarity start = truth;
  start.rotation = (Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Vec3d::UnitZ())) * truth.rotation).normalized();
  start.scale *= 1.05;
  start.translation += Vec3d(0.2, 0.1, -0.1);
  const IcpResult r = registrar.icp(samples, start);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.mesh_from_tracker.rotation.angularDistance(truth.rotation), 1e-5);
  EXPECT_NEAR(r.mesh_from_tracker.scale, truth.scale, 1e-5 * truth.scale);
  EXPECT_LT((r.mesh_from_tracker.translation - truth.translation).norm(), 1e-4);
  EXPECT_LT(r.rms_mesh, 1e-5);
  EXPECT_DOUBLE_EQ(r.inlier_fraction, 1.0);
}

TEST(Icp, NotConvergingIsAResultNotAnException) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(13), 13);
  IcpOptions options;
  options.convergence.max_iterations = 1;
  const IcpResult r = registrar.icp(c.samples_tracker, from_pairs(c), options);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_GT(r.rms, 0);
  options.convergence.max_iterations = 0;
  const IcpResult none = registrar.icp(c.samples_tracker, from_pairs(c), options);
  EXPECT_EQ(none.iterations, 0);
  EXPECT_FALSE(none.converged);
  EXPECT_LT((none.mesh_from_tracker.matrix() - from_pairs(c).matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Icp, FixedScaleKeepsTheInitialScale) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(14), 14);
  Similarity start = from_pairs(c);
  start.scale = c.mesh_from_tracker.scale;
  IcpOptions options;
  options.estimate_scale = false;
  const IcpResult r = registrar.icp(c.samples_tracker, start, options);
  EXPECT_DOUBLE_EQ(r.mesh_from_tracker.scale, c.mesh_from_tracker.scale);
  EXPECT_TRUE(test::within_tolerance(test::registration_error(c, r.mesh_from_tracker)));
}

TEST(Icp, DistancesAreThoseOfTheReturnedTransform) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(15), 15);
  std::vector<double> distances;
  IcpOptions options;
  options.convergence.max_iterations = 3;
  const IcpResult r = registrar.icp(c.samples_tracker, from_pairs(c), options, &distances);
  const std::vector<double> truth = surface_distances(registrar.surface(), c.samples_tracker, r.mesh_from_tracker);
  ASSERT_EQ(distances.size(), truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) EXPECT_NEAR(distances[i], truth[i], 1e-7) << i;
}

TEST(Registrar, ReregistersQuicklyAfterTheObjectWasNudged) {
  Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(16), 16);
  EXPECT_THROW(registrar.reregister(c.samples_tracker), InvalidInput);
  const IcpResult first = registrar.icp(c.samples_tracker, from_pairs(c));
  registrar.set_current(first.mesh_from_tracker);

  // The object slid 1.5 in and turned 10 degrees about its middle on the table: in tracker space it moved
  // by `nudge`.
  Vec3d middle = Vec3d::Zero();
  for (const Vec3d& p : c.samples_tracker) middle += p / static_cast<double>(c.samples_tracker.size());
  Similarity nudge;
  nudge.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(10.0 * 3.14159265 / 180.0, Vec3d(0.2, 0.1, 1).normalized()));
  nudge.translation = middle - nudge.rotation * middle + Vec3d(1.5, -0.5, 0.2);
  test::SyntheticCase moved = c;
  for (Vec3d& p : moved.samples_tracker) p = nudge.apply(p);
  for (Vec3d& p : moved.surface_points_tracker) p = nudge.apply(p);
  moved.mesh_from_tracker = c.mesh_from_tracker * nudge.inverse();

  const IcpResult again = registrar.reregister(moved.samples_tracker);
  EXPECT_TRUE(test::within_tolerance(test::registration_error(moved, again.mesh_from_tracker)));
  ASSERT_TRUE(registrar.current());
  EXPECT_LT((registrar.current()->matrix() - again.mesh_from_tracker.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Registrar, RefitFollowsAMovedMesh) {
  Mesh mesh = test::icosphere(3);
  Registrar registrar(mesh);
  std::vector<Vec3d> samples;  // on the faces, in a frame 1.01 times larger
  for (const SurfacePoint& p : sample_surface(mesh, 500, 4)) samples.push_back(p.position * 1.01);
  for (Vec3f& p : mesh.positions) p = 2.0f * p + Vec3f(1, 0, 0);
  registrar.refit();
  EXPECT_NEAR(registrar.surface_centroid().x(), 1.0, 1e-3);
  Similarity start;
  start.scale = 1.9;
  start.translation = Vec3d(1.1, 0, 0);
  const IcpResult r = registrar.icp(samples, start);
  EXPECT_NEAR(r.mesh_from_tracker.scale, 2.0 / 1.01, 2e-3);
  EXPECT_LT((r.mesh_from_tracker.translation - Vec3d(1, 0, 0)).norm(), 1e-2);
}

TEST(Icp, BadInputIsRejected) {
  const Mesh tet = test::tetrahedron();
  const Registrar registrar(tet);
  const std::vector<Vec3d> two{{0, 0, 0}, {1, 1, 1}};
  EXPECT_THROW(registrar.icp(two, Similarity{}), InvalidInput);
  std::vector<Vec3d> bad{{0, 0, 0}, {1, 1, 1}, {2, 0, 0}};
  bad[1].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(registrar.icp(bad, Similarity{}), InvalidInput);
  const std::vector<Vec3d> ok{{0, 0, 0}, {1, 1, 1}, {2, 0, 0}};
  Similarity zero_scale;
  zero_scale.scale = 0;
  EXPECT_THROW(registrar.icp(ok, zero_scale), InvalidInput);
  IcpOptions options;
  options.robust_cutoff = -1;
  EXPECT_THROW(registrar.icp(ok, Similarity{}, options), InvalidInput);

  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THROW(Registrar{flat}, InvalidInput);
  Mesh out_of_range = test::tetrahedron();
  out_of_range.triangles[0][0] = 99;
  EXPECT_THROW(Registrar{out_of_range}, InvalidInput);
}

TEST(Icp, OneShotMatchesTheRegistrar) {
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(17), 17);
  const IcpResult once = icp(test::registration_bunny(), c.samples_tracker, from_pairs(c));
  const Registrar registrar(test::registration_bunny());
  const IcpResult kept = registrar.icp(c.samples_tracker, from_pairs(c));
  EXPECT_LT((once.mesh_from_tracker.matrix() - kept.mesh_from_tracker.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(once.iterations, kept.iterations);
}

TEST(Icp, MaxCorrespondenceDistanceExcludesFarSamples) {
  const Mesh tet = test::tetrahedron();
  const Registrar registrar(tet);
  std::vector<Vec3d> samples;
  for (const Vec3f& p : tet.positions) samples.push_back(p.cast<double>());
  samples.push_back(Vec3d(50, 50, 50));
  IcpOptions options;
  options.max_correspondence_distance = 1.0;
  const IcpResult r = registrar.icp(samples, Similarity{}, options);
  EXPECT_NEAR(r.inlier_fraction, 0.8, 1e-12);
  EXPECT_LT(r.rms, 1e-6);
}

// Per-axis noise of 0.03 in (the stricter reading of the issue): no unbiased estimator can beat the
// Cramer-Rao bound, computed here in closed form from the Fisher information of the point-to-surface
// residuals. Ours must come within 30% of it over 20 hidden rotations.
TEST(Icp, RotationErrorSitsAtTheCramerRaoBound) {
  const Registrar registrar(test::registration_bunny());
  test::SyntheticOptions per_axis;
  per_axis.noise_in = 0.03 * std::sqrt(3.0);
  double sum_squared_error = 0, sum_bound = 0;
  constexpr int kTrials = 20;
  for (int trial = 0; trial < kTrials; ++trial) {
    const std::uint64_t seed = 500 + static_cast<std::uint64_t>(trial);
    const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(seed), seed, per_axis);
    const IcpResult r = registrar.icp(c.samples_tracker, from_pairs(c));
    const double angle = r.mesh_from_tracker.rotation.angularDistance(c.mesh_from_tracker.rotation);
    sum_squared_error += angle * angle;

    // Fisher information of (rotation, translation, scale) at the truth, mesh frame.
    const double sigma_mesh = 0.03 * c.mesh_from_tracker.scale;
    Vec3d centroid = Vec3d::Zero();
    for (const Vec3d& p : c.surface_points_tracker) centroid += c.mesh_from_tracker.apply(p);
    centroid /= static_cast<double>(c.surface_points_tracker.size());
    Eigen::Matrix<double, 7, 7> fisher = Eigen::Matrix<double, 7, 7>::Zero();
    for (std::size_t i = 0; i < c.surface_points_tracker.size(); ++i) {
      if (c.lifted[i]) continue;
      const Vec3d x = c.mesh_from_tracker.apply(c.surface_points_tracker[i]) - centroid;
      const Vec3d& n = c.surface_normals_mesh[i];
      Eigen::Matrix<double, 7, 1> j;
      j << x.cross(n), n, n.dot(x);
      fisher += j * j.transpose() / (sigma_mesh * sigma_mesh);
    }
    const Eigen::Matrix<double, 7, 7> covariance = fisher.inverse();
    sum_bound += covariance.topLeftCorner<3, 3>().trace();  // E[angle^2] for small rotations
  }
  const double rms_error_deg = std::sqrt(sum_squared_error / kTrials) * 180.0 / 3.14159265358979;
  const double rms_bound_deg = std::sqrt(sum_bound / kTrials) * 180.0 / 3.14159265358979;
  EXPECT_LT(rms_error_deg, 1.3 * rms_bound_deg) << "bound " << rms_bound_deg << " deg";
  EXPECT_GT(rms_error_deg, 0.7 * rms_bound_deg) << "better than the bound: the test case is not what it claims";
}

TEST(Icp, NoiseConventionOfTheSyntheticCase) {
  // The 3-D RMS length of the noise is noise_in (here with nothing lifted).
  test::SyntheticOptions options;
  options.lifted_fraction = 0;
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(3), 3, options);
  double sum2 = 0;
  for (std::size_t i = 0; i < c.samples_tracker.size(); ++i) {
    sum2 += (c.samples_tracker[i] - c.surface_points_tracker[i]).squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(c.samples_tracker.size())), 0.03, 0.002);
}

}  // namespace
}  // namespace scanpaint::registration
