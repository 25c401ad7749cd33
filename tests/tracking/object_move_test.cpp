// The virtual world's scripted object move (WorldOptions::scripted_move): the object turns and shifts over
// its time span, its station-2 sensor moves with it, the hand keeps touching the moved surface, and the
// object's reference re-expresses that hand as if the object had stayed.

#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "core/errors.h"
#include "support/test_meshes.h"
#include "tracking/object_reference.h"
#include "tracking/virtual_world.h"

namespace scanpaint::tracking {
namespace {

ObjectMove object_move_quarter_turn() {
  ObjectMove m;
  m.start_s = 1.0;
  m.duration_s = 2.0;
  m.axis = Eigen::Vector3d(0, 0, 3);  // not unit: normalized
  m.turn_deg = 90;
  m.shift_in = Eigen::Vector3d(1, -2, 0.5);
  return m;
}

VirtualWorld object_move_world(std::optional<ObjectMove> move, HandScript script = {}) {
  Mesh mesh = scanpaint::test::icosphere(2);
  WorldOptions options;
  options.scripted_move = move;
  return VirtualWorld(mesh, random_placement(mesh, 4.0, 7), std::move(script), options);
}

TEST(ObjectMove, TurnsAndShiftsAboutTheCentreOverItsSpanThenStays) {
  const VirtualWorld world = object_move_world(object_move_quarter_turn());
  const Similarity rest = world.mesh_from_tracker().inverse();
  const Aabb box = bounds(world.mesh());
  const Eigen::Vector3d centre_mesh = (0.5 * (box.min + box.max)).cast<double>();
  const Eigen::Vector3d centre = rest.apply(centre_mesh);  // the centre of the object's box, placed
  for (double t : {0.0, 0.99}) {
    EXPECT_LT((world.tracker_from_mesh(t).matrix() - rest.matrix()).norm(), 1e-12) << t;
  }
  // Half way (eased: half the turn, half the shift); at and after the end, the whole move.
  const auto expect_moved = [&](double t, double fraction) {
    const Similarity now = world.tracker_from_mesh(t);
    EXPECT_LT((now.apply(centre_mesh) - (centre + fraction * Eigen::Vector3d(1, -2, 0.5))).norm(), 1e-9) << t;
    const Eigen::Quaterniond turn = now.rotation * rest.rotation.conjugate();
    EXPECT_NEAR(turn.angularDistance(Eigen::Quaterniond::Identity()), fraction * std::numbers::pi / 2, 1e-9) << t;
    EXPECT_LT((turn * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 1e-9) << t;  // about +Z
  };
  expect_moved(2.0, 0.5);
  expect_moved(3.0, 1.0);
  expect_moved(30.0, 1.0);
}

TEST(ObjectMove, TheObjectsSensorMovesWithIt) {
  const VirtualWorld world = object_move_world(object_move_quarter_turn());
  // The sensor's pose in the mesh frame does not change.
  const auto in_mesh = [&](double t) {
    const Similarity mesh_from_tracker = world.tracker_from_mesh(t).inverse();
    const RigidPose sensor = world.object_sensor(t);
    return std::pair{mesh_from_tracker.apply(sensor.position), (mesh_from_tracker.rotation * sensor.orientation).normalized()};
  };
  const auto [p0, q0] = in_mesh(0.0);
  for (double t : {1.5, 2.0, 2.7, 5.0}) {
    const auto [p, q] = in_mesh(t);
    EXPECT_LT((p - p0).norm(), 1e-9) << t;
    EXPECT_LT(q.angularDistance(q0), 1e-9) << t;
  }
  EXPECT_GT((world.object_sensor(5.0).position - world.object_sensor(0.0).position).norm(), 1.0);
}

TEST(ObjectMove, TheHandTouchesTheMovedObjectAndTheReferenceUndoesTheMove) {
  HandScript scan;
  scan.kind = HandScript::Kind::scan;
  scan.scan_count = 400;
  scan.scan_point_s = 0.01;  // 4 s of touches, the move from 1 s to 3 s
  const VirtualWorld world = object_move_world(object_move_quarter_turn(), scan);
  ObjectReference reference;
  std::size_t checked = 0;
  double largest_move = 0;
  for (std::size_t k = 0; k < scan.scan_count; ++k) {
    const double t = (static_cast<double>(k) + 0.5) * scan.scan_point_s;
    const RigidPose sensor = world.object_sensor(t);
    PoseSample r;
    r.t_s = t;
    r.station = 2;
    r.position = sensor.position;
    r.orientation = sensor.orientation;
    reference.process(r);
    const HandState hand = world.hand(t);
    PoseSample s;
    s.t_s = t;
    s.position = hand.tip;
    s.orientation = hand.orientation;
    const auto anchored = reference.process(s);
    ASSERT_TRUE(anchored);
    // The hand is on the surface where the object is now (the unit sphere, placed), and re-expressed it is
    // where that point was before the move.
    EXPECT_NEAR(world.tracker_from_mesh(t).inverse().apply(hand.tip).norm(), 1.0, 0.05) << k;
    const Eigen::Vector3d at_rest = world.mesh_from_tracker().apply(anchored->position);
    const Eigen::Vector3d truth = world.scan_points()[k].position;
    EXPECT_LT((at_rest - truth).norm(), 1e-9) << k;
    largest_move = std::max(largest_move, (hand.tip - world.mesh_from_tracker().inverse().apply(truth)).norm());
    ++checked;
  }
  EXPECT_EQ(checked, 400u);
  EXPECT_GT(largest_move, 1.0);  // the object did move under the hand (inches)
}

TEST(ObjectMove, RefusesUnusableMoves) {
  ObjectMove bad = object_move_quarter_turn();
  bad.duration_s = 0;
  EXPECT_THROW(object_move_world(bad), InvalidInput);
  bad = object_move_quarter_turn();
  bad.axis = Eigen::Vector3d::Zero();
  EXPECT_THROW(object_move_world(bad), InvalidInput);
  bad = object_move_quarter_turn();
  bad.shift_in.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(object_move_world(bad), InvalidInput);
  bad = object_move_quarter_turn();
  bad.turn_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(object_move_world(bad), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::tracking
