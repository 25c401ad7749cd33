#include "app/registration_wizard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/errors.h"
#include "registration/coarse_alignment.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

// A hidden tracker placement of the unit icosphere: p_mesh = truth(p_tracker).
Similarity hidden_truth() {
  Similarity t;
  t.scale = 0.4;  // mesh units per tracker unit
  t.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized()));
  t.translation = Vec3d(0.3, -0.2, 0.5);
  return t;
}

// Tracker-space samples of a lopsided surface (an icosphere squashed along two axes, so that no rotation
// maps it onto itself) at random vertices.
class WizardTest : public ::testing::Test {
 protected:
  WizardTest() : mesh_(make_mesh()), wizard_(mesh_) {}
  static Mesh make_mesh() {
    Mesh m = test::icosphere(3);
    for (Vec3f& p : m.positions) {
      p = Vec3f(p.x() * 1.6f, p.y() * 0.9f, p.z() * 0.6f);
      if (p.x() > 0) p.y() += 0.3f * p.x();
    }
    compute_vertex_normals(m);
    return m;
  }
  void collect(std::size_t count) {
    const Similarity to_tracker = hidden_truth().inverse();
    std::mt19937 rng(5);
    std::uniform_int_distribution<std::size_t> pick(0, mesh_.vertex_count() - 1);
    for (std::size_t i = 0; i < count; ++i)
      wizard_.add_sample(to_tracker.apply(mesh_.positions[pick(rng)].cast<double>()));
  }
  void add_pairs(std::initializer_list<std::uint32_t> vertices) {
    const Similarity to_tracker = hidden_truth().inverse();
    for (const std::uint32_t v : vertices) {
      const Vec3d m = mesh_.positions[v].cast<double>();
      wizard_.pick_mesh_point(m);
      wizard_.touch_tracker_point(to_tracker.apply(m));
    }
  }
  Mesh mesh_;
  RegistrationWizard wizard_;
};

TEST_F(WizardTest, PairsCompleteInEitherOrder) {
  wizard_.pick_mesh_point({1, 2, 3});
  EXPECT_TRUE(wizard_.pending_mesh_point());
  wizard_.touch_tracker_point({4, 5, 6});
  ASSERT_EQ(wizard_.pairs().size(), 1u);
  wizard_.touch_tracker_point({7, 8, 9});
  wizard_.pick_mesh_point({0, 0, 1});
  ASSERT_EQ(wizard_.pairs().size(), 2u);
  EXPECT_EQ(wizard_.pairs()[1].tracker, Vec3d(7, 8, 9));
  wizard_.pick_mesh_point({5, 5, 5});
  wizard_.remove_last_pair();  // drops the pending pick first
  EXPECT_EQ(wizard_.pairs().size(), 2u);
  EXPECT_FALSE(wizard_.pending_mesh_point());
  wizard_.remove_last_pair();
  EXPECT_EQ(wizard_.pairs().size(), 1u);
}

TEST_F(WizardTest, HornFromPairsRecoversThePlacement) {
  add_pairs({0, 40, 90, 200, 400});
  wizard_.horn_align();
  const Similarity& m = wizard_.mesh_from_tracker();
  EXPECT_NEAR(m.scale, hidden_truth().scale, 1e-6);
  EXPECT_LT(m.rotation.angularDistance(hidden_truth().rotation), 1e-6);
  EXPECT_EQ(wizard_.step(), WizardStep::refine);
}

TEST_F(WizardTest, RoughAlignmentGetsScaleAndCentroidNotRotation) {
  add_pairs({0, 40, 90, 200});
  wizard_.rough_align();
  const Similarity& m = wizard_.mesh_from_tracker();
  EXPECT_NEAR(m.scale, hidden_truth().scale, 1e-6);
  // The pairs' tracker centroid lands on their mesh centroid.
  Vec3d tracker_c = Vec3d::Zero(), mesh_c = Vec3d::Zero();
  for (const auto& p : wizard_.pairs()) {
    tracker_c += p.tracker / 4.0;
    mesh_c += p.mesh / 4.0;
  }
  EXPECT_NEAR((m.apply(tracker_c) - mesh_c).norm(), 0, 1e-9);
  EXPECT_GT(m.rotation.angularDistance(hidden_truth().rotation), 0.1);
}

TEST_F(WizardTest, DegeneratePairsAreRefused) {
  wizard_.pick_mesh_point({0, 0, 0});
  wizard_.touch_tracker_point({0, 0, 0});
  EXPECT_THROW(wizard_.horn_align(), InvalidInput);
  EXPECT_FALSE(wizard_.has_alignment());
}

TEST_F(WizardTest, HandRefinementMovesAndTurnsAboutTheSamplesCentroid) {
  collect(50);
  wizard_.set_mesh_from_tracker(hidden_truth());
  const auto before = wizard_.samples_in_mesh();
  wizard_.translate({0.1, 0, 0});
  const auto moved = wizard_.samples_in_mesh();
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_NEAR((moved[i] - before[i] - Vec3f(0.1f, 0, 0)).norm(), 0, 1e-5f);
  Vec3f c = Vec3f::Zero();
  for (const Vec3f& p : moved) c += p / static_cast<float>(moved.size());
  wizard_.rotate(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3d::UnitZ())));
  const auto turned = wizard_.samples_in_mesh();
  Vec3f c2 = Vec3f::Zero();
  for (const Vec3f& p : turned) c2 += p / static_cast<float>(turned.size());
  EXPECT_NEAR((c2 - c).norm(), 0, 1e-5f);
  EXPECT_NEAR((turned[0] - c).norm(), (moved[0] - c).norm(), 1e-5f);
  EXPECT_THROW(wizard_.rotate(Eigen::Quaterniond(2, 0, 0, 0)), InvalidInput);
}

TEST_F(WizardTest, IcpFromAHandAlignmentConvergesAndColoursResiduals) {
  collect(400);
  // Off by a small turn and shift, as after a rough alignment and hand refinement.
  Similarity start = hidden_truth();
  start.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.08, Vec3d::UnitY())) * start.rotation;
  start.translation += Vec3d(0.05, -0.03, 0.02);
  wizard_.set_mesh_from_tracker(start);
  EXPECT_EQ(wizard_.sample_colors()[0], (Rgba8{170, 60, 220, 255}));  // purple before ICP
  wizard_.run_icp();
  EXPECT_EQ(wizard_.step(), WizardStep::done);
  ASSERT_TRUE(wizard_.record());
  EXPECT_LT(wizard_.mesh_from_tracker().rotation.angularDistance(hidden_truth().rotation), 1e-3);
  EXPECT_NEAR(wizard_.mesh_from_tracker().scale, hidden_truth().scale, 1e-3);
  ASSERT_EQ(wizard_.residuals().size(), 400u);
  // Exact samples: every residual tiny, every colour green.
  for (const Rgba8& c : wizard_.sample_colors()) {
    EXPECT_GT(c.g, 200);
    EXPECT_LT(c.r, 60);
  }
}

TEST_F(WizardTest, AutoNeedsNoPairs) {
  collect(300);
  EXPECT_THROW(wizard_.run_auto(0), InvalidInput);
  wizard_.run_auto(hidden_truth().scale);
  EXPECT_LT(wizard_.mesh_from_tracker().rotation.angularDistance(hidden_truth().rotation), 1e-3);
  EXPECT_EQ(wizard_.record()->method, "auto+icp");
  EXPECT_TRUE(wizard_.record()->confidence);
}

TEST_F(WizardTest, AutoLeavesOutWildSamples) {
  collect(300);
  wizard_.add_sample(Vec3d(1e30, -1e30, 5));
  wizard_.add_sample(Vec3d(3e6, 0, 0));
  wizard_.add_sample(Vec3d(std::numeric_limits<double>::quiet_NaN(), 0, 0));  // dropped on entry
  ASSERT_EQ(wizard_.samples().size(), 302u);
  wizard_.run_auto(hidden_truth().scale);
  EXPECT_LT(wizard_.mesh_from_tracker().rotation.angularDistance(hidden_truth().rotation), 1e-3);
  EXPECT_EQ(wizard_.record()->rejected_samples, 2u);
  bool said = false;
  for (const std::string& w : wizard_.record()->warnings) said |= w.find("far from every other") != std::string::npos;
  EXPECT_TRUE(said);
  ASSERT_EQ(wizard_.residuals().size(), 302u);
  EXPECT_TRUE(std::isinf(wizard_.residuals()[300]));
  EXPECT_TRUE(std::isinf(wizard_.residuals()[301]));
  const std::vector<Rgba8> colours = wizard_.sample_colors();
  EXPECT_EQ(colours[300], (Rgba8{128, 128, 128, 255}));
}

TEST(WizardAmbiguity, AmbiguousAutoIsRefusedUntilAccepted) {
  const Mesh mesh = test::closed_cylinder();
  RegistrationWizard wizard(mesh);
  const Similarity to_tracker = hidden_truth().inverse();
  std::mt19937 rng(8);
  std::uniform_int_distribution<std::size_t> pick(0, mesh.vertex_count() - 1);
  for (int i = 0; i < 600; ++i) wizard.add_sample(to_tracker.apply(mesh.positions[pick(rng)].cast<double>()));
  try {
    wizard.run_auto(hidden_truth().scale);
    ADD_FAILURE() << "applied an ambiguous alignment";
  } catch (const registration::AmbiguousAlignment& e) {
    EXPECT_NE(std::string(e.what()).find("ambiguous"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pairs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("accept"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(wizard.has_alignment());
  EXPECT_FALSE(wizard.record());
  EXPECT_NE(wizard.step(), WizardStep::done);
  ASSERT_TRUE(wizard.has_pending_ambiguous());
  wizard.accept_ambiguous();
  EXPECT_FALSE(wizard.has_pending_ambiguous());
  ASSERT_TRUE(wizard.record());
  EXPECT_TRUE(wizard.record()->ambiguous);
  ASSERT_TRUE(wizard.record()->confidence);
  EXPECT_LT(*wizard.record()->confidence, 0.5);
  // One of the poses that fit: the samples lie on the surface.
  EXPECT_LT(wizard.record()->rms, 1e-3);
  EXPECT_THROW(wizard.accept_ambiguous(), InvalidInput);
  // Accepting up front applies the guess at once.
  RegistrationWizard eager(mesh);
  for (const Vec3d& s : wizard.samples()) eager.add_sample(s);
  eager.run_auto(hidden_truth().scale, true);
  EXPECT_TRUE(eager.record()->ambiguous);
}

TEST_F(WizardTest, UnambiguousAutoIsApplied) {
  collect(300);
  EXPECT_NO_THROW(wizard_.run_auto(hidden_truth().scale));
  EXPECT_FALSE(wizard_.has_pending_ambiguous());
  EXPECT_FALSE(wizard_.record()->ambiguous);
}

TEST_F(WizardTest, SaveAndLoadTheRegistration) {
  test::TempDir dir;
  wizard_.set_mesh_from_tracker(hidden_truth());
  wizard_.save(dir / "reg.json", LengthUnit::in, LengthUnit::m);
  RegistrationWizard other(mesh_);
  other.load(dir / "reg.json");
  EXPECT_TRUE(other.has_alignment());
  EXPECT_TRUE(other.mesh_from_tracker().matrix().isApprox(hidden_truth().matrix(), 1e-12));
  EXPECT_THROW(other.load(dir / "missing.json"), IoError);
}

}  // namespace
}  // namespace scanpaint::app
