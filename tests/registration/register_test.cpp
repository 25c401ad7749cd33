#include "registration/register.h"

#include <gtest/gtest.h>

#include "bunny_fixture.h"
#include "core/errors.h"
#include "support/test_meshes.h"
#include "synthetic_case.h"

namespace scanpaint::registration {
namespace {

TEST(RegisterSamples, WithPairs) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(301), 301);
  RegisterOptions options;
  options.tracker_units = LengthUnit::in;
  const RegistrationRecord r = register_samples(registrar, c.samples_tracker, c.pairs, options);
  EXPECT_EQ(r.method, "pairs+icp");
  EXPECT_TRUE(test::within_tolerance(test::registration_error(c, r.mesh_from_tracker)));
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.rms_mm, r.rms * 25.4, 1e-12);
  EXPECT_GT(r.timings_ms.at("icp"), 0.0);
  EXPECT_GT(r.timings_ms.at("pairs"), 0.0);
  EXPECT_EQ(r.timings_ms.at("coarse"), 0.0);
  EXPECT_FALSE(r.confidence);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
}

TEST(RegisterSamples, WithoutPairsUsesTheUnits) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(302), 302);
  RegisterOptions options;
  options.tracker_units = LengthUnit::in;
  options.mesh_units = LengthUnit::m;
  const RegistrationRecord r = register_samples(registrar, c.samples_tracker, {}, options);
  EXPECT_EQ(r.method, "auto+icp");
  EXPECT_TRUE(test::within_tolerance(test::registration_error(c, r.mesh_from_tracker)));
  ASSERT_TRUE(r.confidence);
  EXPECT_GT(*r.confidence, 0.5);
  EXPECT_GT(r.timings_ms.at("coarse"), 0.0);
  EXPECT_DOUBLE_EQ(r.mesh_from_tracker.scale, 0.0254) << "known units fix the scale";
}

TEST(RegisterSamples, WithoutPairsOrUnitsTheScaleMustComeFromSomewhere) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(303), 303);
  RegisterOptions options;  // mesh units unknown
  try {
    register_samples(registrar, c.samples_tracker, {}, options);
    ADD_FAILURE() << "registered without a scale";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("scale"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pairs"), std::string::npos) << e.what();
  }
}

TEST(RegisterSamples, PairsAloneAndMismatchedUnits) {
  const Registrar registrar(test::registration_bunny());
  const test::SyntheticCase c = test::make_synthetic_case(test::registration_bunny(), test::random_rotation(304), 304);
  RegisterOptions options;
  options.mesh_units = LengthUnit::mm;  // wrong: the mesh is in metres
  const RegistrationRecord r = register_samples(registrar, {}, c.pairs, options);
  EXPECT_EQ(r.method, "pairs");
  EXPECT_EQ(r.iterations, 0);
  // Four pairs with 0.1 in error: the residual is of that order.
  EXPECT_GT(r.rms, 0.01);
  EXPECT_LT(r.rms, 0.2);
  ASSERT_FALSE(r.warnings.empty());
  bool mentions_scale = false;
  for (const auto& w : r.warnings) mentions_scale |= w.find("scale") != std::string::npos;
  EXPECT_TRUE(mentions_scale);
  EXPECT_THROW(register_samples(registrar, {}, {}, options), InvalidInput);
  std::vector<CorrespondencePair> two(c.pairs.begin(), c.pairs.begin() + 2);
  EXPECT_THROW(register_samples(registrar, c.samples_tracker, two, options), InvalidInput);
}

TEST(RegisterSamples, ScaleFromUnits) {
  EXPECT_DOUBLE_EQ(*scale_from_units(LengthUnit::in, LengthUnit::m), 0.0254);
  EXPECT_DOUBLE_EQ(*scale_from_units(LengthUnit::in, LengthUnit::mm), 25.4);
  EXPECT_DOUBLE_EQ(*scale_from_units(LengthUnit::cm, LengthUnit::in), 1.0 / 2.54);
  EXPECT_FALSE(scale_from_units(LengthUnit::in, LengthUnit::unknown));
}

TEST(Quality, WarnsWhenTheResidualIsWellAboveTrackerNoise) {
  IcpResult good;
  good.rms = 0.03;
  good.inlier_fraction = 0.97;
  good.converged = true;
  QualityReport q = assess_quality(good, LengthUnit::in);
  EXPECT_NEAR(q.rms_mm, 0.762, 1e-12);
  EXPECT_TRUE(q.warnings.empty());
  IcpResult bad = good;
  bad.rms = 0.1;
  q = assess_quality(bad, LengthUnit::in);
  ASSERT_EQ(q.warnings.size(), 1u);
  EXPECT_NE(q.warnings[0].find("tracker noise"), std::string::npos) << q.warnings[0];
  bad.inlier_fraction = 0.5;
  bad.converged = false;
  EXPECT_EQ(assess_quality(bad, LengthUnit::in).warnings.size(), 3u);
  const QualityReport unknown = assess_quality(good, LengthUnit::unknown);
  EXPECT_TRUE(std::isnan(unknown.rms_mm));
  QualityOptions nonsense;
  nonsense.tracker_noise_mm = -1;
  EXPECT_THROW(assess_quality(good, LengthUnit::in, nonsense), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::registration
