// A sensor on the object: moving object and sensor together leaves the stylus's anchored pose unchanged.

#include <gtest/gtest.h>

#include <random>

#include "core/errors.h"
#include "tracking/object_reference.h"

namespace scanpaint::tracking {
namespace {

RigidPose random_pose(std::mt19937& rng, double spread) {
  std::normal_distribution<double> g(0, 1);
  return {spread * Eigen::Vector3d(g(rng), g(rng), g(rng)), Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized()};
}

PoseSample sample_of(const RigidPose& p, int station, double t) {
  PoseSample s;
  s.station = station;
  s.position = p.position;
  s.orientation = p.orientation;
  s.t_s = t;
  return s;
}

TEST(ObjectReference, AnchoredStylusIsInvariantUnderMovesOfTheObject) {
  std::mt19937 rng(5);
  ObjectReference ref;
  const RigidPose sensor0 = random_pose(rng, 10);        // where the object's sensor is at registration
  const RigidPose stylus_on_object = random_pose(rng, 3);  // a stylus pose held fixed relative to the object
  const RigidPose stylus0 = sensor0 * stylus_on_object;
  EXPECT_FALSE(ref.process(sample_of(stylus0, 1, 0)));  // no reference yet
  EXPECT_FALSE(ref.process(sample_of(sensor0, 2, 0)));
  for (int i = 0; i < 100; ++i) {
    const RigidPose move = random_pose(rng, 5);  // the object (and its sensor) carried elsewhere
    const double t = 0.01 * (i + 1);
    ref.process(sample_of(move * sensor0, 2, t));
    const auto out = ref.process(sample_of(move * stylus0, 1, t));
    ASSERT_TRUE(out);
    EXPECT_LT((out->position - stylus0.position).norm(), 1e-9);
    EXPECT_LT(out->orientation.angularDistance(stylus0.orientation), 1e-9);
    EXPECT_NE(out->status & pose_status::kRelativeToReference, 0u);
    EXPECT_EQ(out->status & pose_status::kReferenceStale, 0u);
  }
  const RigidPose rel = ObjectReference::relative(sensor0, stylus0);
  EXPECT_LT((rel.position - stylus_on_object.position).norm(), 1e-9);
}

TEST(ObjectReference, FlagsStaleAndFaultyReferences) {
  ObjectReference ref;
  PoseSample r;
  r.station = 2;
  r.t_s = 0;
  r.status = 'E';
  ref.process(r);
  PoseSample s;
  s.t_s = 1.0;
  const auto out = ref.process(s);
  ASSERT_TRUE(out);
  EXPECT_NE(out->status & pose_status::kReferenceStale, 0u);
  EXPECT_NE(out->status & pose_status::kReferenceDeviceError, 0u);
  PoseSample other;
  other.station = 3;
  EXPECT_FALSE(ref.process(other));
}

TEST(ObjectReference, ReAnchoringChangesTheFrameAndBadStationsAreRejected) {
  ObjectReference ref;
  EXPECT_FALSE(ref.anchor_to_current());
  PoseSample r;
  r.station = 2;
  ref.process(r);
  r.position = {1, 0, 0};
  ref.process(r);
  ASSERT_TRUE(ref.anchor_to_current());
  EXPECT_EQ(ref.anchor()->position, Eigen::Vector3d(1, 0, 0));
  EXPECT_THROW(ObjectReference(ObjectReferenceConfig{1, 1, 0.1}), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::tracking
