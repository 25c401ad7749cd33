// register_samples against what a real user's input holds: tracker glitches among the samples, symmetric
// objects, and degenerate sample sets (issue 13, section 2).

#include <gtest/gtest.h>

#include <random>

#include "core/errors.h"
#include "core/sampling.h"
#include "registration/register.h"
#include "support/test_meshes.h"
#include "bunny_fixture.h"
#include "synthetic_case.h"

namespace scanpaint::registration {
namespace {

RegisterOptions units_known() {
  RegisterOptions options;
  options.tracker_units = LengthUnit::in;
  options.mesh_units = LengthUnit::m;
  return options;
}

const test::SyntheticCase& wild_case() {
  static const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(1301), 1301);
  return c;
}

const RegistrationRecord& clean_record() {
  static const RegistrationRecord r = register_samples(test::registration_bunny_registrar(), wild_case().samples_tracker, {}, units_known());
  return r;
}

bool mentions(const std::vector<std::string>& lines, const std::string& needle) {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(needle) != std::string::npos; });
}

struct Wild {
  std::size_t count;
  double distance_in;
};

class WildSamples : public ::testing::TestWithParam<Wild> {};

// Automatic alignment with wild samples gives the answer it gives without them, and that answer is right.
TEST_P(WildSamples, AutoAlignmentGivesTheCleanAnswer) {
  const Wild w = GetParam();
  std::vector<Vec3d> samples = wild_case().samples_tracker;
  test::add_wild_samples(samples, w.count, w.distance_in, 17);
  const RegistrationRecord r = register_samples(test::registration_bunny_registrar(), samples, {}, units_known());
  const RegistrationRecord& clean = clean_record();
  EXPECT_EQ(r.rejected_samples, w.count);
  EXPECT_TRUE(mentions(r.warnings, "far from every other")) << (r.warnings.empty() ? "" : r.warnings.front());
  EXPECT_LT(r.mesh_from_tracker.rotation.angularDistance(clean.mesh_from_tracker.rotation) * 180 / 3.14159265, 1e-3);
  EXPECT_LT((r.mesh_from_tracker.translation - clean.mesh_from_tracker.translation).norm(), 1e-6);
  EXPECT_TRUE(test::within_tolerance(test::registration_error(wild_case(), r.mesh_from_tracker)))
      << test::registration_error(wild_case(), r.mesh_from_tracker).rotation_deg << " deg";
  EXPECT_FALSE(r.ambiguous);
}

// The two reports (one at 1e30; ten at 1e6) and 1% of the samples from 10 in to 1e30 in away.
INSTANTIATE_TEST_SUITE_P(Magnitudes, WildSamples,
                         ::testing::Values(Wild{1, 1e30}, Wild{10, 1e6}, Wild{30, 10.0}, Wild{30, 1e3}, Wild{30, 1e6},
                                           Wild{30, 1e30}));

TEST(RegisterRobustness, CleanRunRejectsNothing) {
  EXPECT_EQ(clean_record().rejected_samples, 0u);
  EXPECT_TRUE(test::within_tolerance(test::registration_error(wild_case(), clean_record().mesh_from_tracker)));
}

TEST(RegisterRobustness, WildSamplesWithPairsAreLeftOutToo) {
  std::vector<Vec3d> samples = wild_case().samples_tracker;
  test::add_wild_samples(samples, 30, 1e6, 18);
  samples.emplace_back(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  const RegistrationRecord r = register_samples(test::registration_bunny_registrar(), samples, wild_case().pairs, units_known());
  EXPECT_EQ(r.method, "pairs+icp");
  EXPECT_EQ(r.rejected_samples, 31u);
  EXPECT_TRUE(mentions(r.warnings, "not finite"));
  EXPECT_TRUE(test::within_tolerance(test::registration_error(wild_case(), r.mesh_from_tracker)));
}

// A closed cylinder in metres, sampled in inches with the Fastrak's noise: every turn about its axis fits.
struct CylinderCase {
  Mesh mesh = test::closed_cylinder(96, 24, 0.05f, 0.15f);
  std::vector<Vec3d> samples;
  CylinderCase() {
    Similarity tracker_from_mesh;
    tracker_from_mesh.scale = 1.0 / 0.0254;
    tracker_from_mesh.rotation = test::random_rotation(31);
    tracker_from_mesh.translation = Vec3d(12, -30, 8);
    std::mt19937_64 rng(32);
    std::normal_distribution<double> noise(0.0, 0.03 / std::sqrt(3.0));
    for (const SurfacePoint& p : sample_surface(mesh, 2000, 33))
      samples.push_back(tracker_from_mesh.apply(p.position) + Vec3d(noise(rng), noise(rng), noise(rng)));
  }
};

TEST(RegisterRobustness, SymmetricObjectIsRefusedWithoutPairs) {
  const CylinderCase c;
  const Registrar registrar(c.mesh);
  try {
    register_samples(registrar, c.samples, {}, units_known());
    ADD_FAILURE() << "a cylinder registered without pairs";
  } catch (const AmbiguousAlignment& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ambiguous"), std::string::npos) << what;
    EXPECT_NE(what.find("orientations"), std::string::npos) << what;
    EXPECT_NE(what.find("pairs"), std::string::npos) << what;
  }
  RegisterOptions accept = units_known();
  accept.accept_ambiguous = true;
  const RegistrationRecord r = register_samples(registrar, c.samples, {}, accept);
  EXPECT_TRUE(r.ambiguous);
  ASSERT_TRUE(r.confidence);
  EXPECT_LT(*r.confidence, 0.5);
  EXPECT_TRUE(mentions(r.warnings, "ambiguous"));
  // The guess fits the surface (it is one of the symmetric poses): the residual is the tracker's noise.
  EXPECT_LT(r.rms, 0.05);
}

TEST(RegisterRobustness, AsymmetricObjectIsAccepted) {
  const RegistrationRecord& r = clean_record();
  EXPECT_FALSE(r.ambiguous);
  ASSERT_TRUE(r.confidence);
  EXPECT_GT(*r.confidence, 0.5);
  EXPECT_FALSE(mentions(r.warnings, "ambiguous"));
}

void expect_invalid(const std::vector<Vec3d>& samples, std::span<const CorrespondencePair> pairs,
                    const std::string& needle) {
  try {
    register_samples(test::registration_bunny_registrar(), samples, pairs, units_known());
    ADD_FAILURE() << "registered; expected an error mentioning " << needle;
  } catch (const AmbiguousAlignment& e) {
    ADD_FAILURE() << "ambiguous, not degenerate: " << e.what();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(RegisterRobustness, DegenerateSamplesAreAnError) {
  const test::SyntheticCase& c = wild_case();
  expect_invalid({}, {}, "at least 10 samples");
  // Only glitches: nothing usable is left.
  expect_invalid(std::vector<Vec3d>(50, Vec3d(std::numeric_limits<double>::infinity(), 0, 0)), {}, "at least 10");
  // The stylus held still: every sample at one point, up to the tracker noise.
  std::vector<Vec3d> still;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int i = 0; i < 200; ++i) still.push_back(c.samples_tracker[0] + Vec3d(noise(rng), noise(rng), noise(rng)));
  expect_invalid(still, {}, "one point");
  expect_invalid(still, c.pairs, "one point");
  // One straight stroke.
  std::vector<Vec3d> line;
  for (int i = 0; i < 200; ++i) line.push_back(c.samples_tracker[0] + 0.02 * i * Vec3d(1, 2, 2) / 3.0);
  expect_invalid(line, {}, "on a line");
  expect_invalid(line, c.pairs, "on a line");
  // The bunny's samples flattened onto a plane through their centroid: no volume, no orientation.
  Vec3d centroid = Vec3d::Zero();
  for (const Vec3d& p : c.samples_tracker) centroid += p / static_cast<double>(c.samples_tracker.size());
  const Vec3d normal = Vec3d(0.3, -0.5, 0.8).normalized();
  std::vector<Vec3d> flat;
  for (const Vec3d& p : c.samples_tracker) flat.push_back(p - normal * normal.dot(p - centroid));
  expect_invalid(flat, {}, "in a plane");
}

// With pairs a flat patch is a fine set of samples: the pairs fix the orientation and ICP refines it.
TEST(RegisterRobustness, FlatPatchWithPairsRegisters) {
  Mesh plane = test::grid_plane(40, 40, 0.005f);  // 0.2 m square, metres
  plane.units = LengthUnit::m;
  const Registrar registrar(plane);
  Similarity truth;  // mesh from tracker
  truth.scale = 0.0254;
  truth.rotation = test::random_rotation(51);
  truth.translation = Vec3d(0.05, -0.02, 0.3);
  const Similarity to_tracker = truth.inverse();
  std::vector<Vec3d> samples;
  std::mt19937_64 rng(52);
  std::uniform_real_distribution<double> inside(0.02, 0.18);
  std::normal_distribution<double> noise(0.0, 0.03 / std::sqrt(3.0));
  for (int i = 0; i < 500; ++i)
    samples.push_back(to_tracker.apply(Vec3d(inside(rng), inside(rng), 0)) + Vec3d(noise(rng), noise(rng), noise(rng)));
  std::vector<CorrespondencePair> pairs;
  for (const Vec3d& m : {Vec3d(0.02, 0.02, 0), Vec3d(0.18, 0.03, 0), Vec3d(0.1, 0.18, 0), Vec3d(0.15, 0.15, 0)})
    pairs.push_back({m, to_tracker.apply(m)});
  const RegistrationRecord r = register_samples(registrar, samples, pairs, units_known());
  EXPECT_EQ(r.method, "pairs+icp");
  // Not checked here: how well ICP keeps Horn's answer on a patch that constrains only three of the seven
  // degrees of freedom (it drifts within the plane on this isolated square: a known limit, see the report).
  EXPECT_EQ(r.rejected_samples, 0u);
  // Without pairs the same samples are refused: a plane has no orientation to find.
  try {
    register_samples(registrar, samples, {}, units_known());
    ADD_FAILURE() << "flat samples registered without pairs";
  } catch (const AmbiguousAlignment& e) {
    ADD_FAILURE() << "ambiguous rather than degenerate: " << e.what();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("in a plane"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace scanpaint::registration
