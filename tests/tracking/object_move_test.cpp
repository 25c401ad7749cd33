// The virtual world's scripted object move (WorldOptions::scripted_move): the object turns and shifts over
// its time span, its station-2 sensor moves with it, the hand keeps touching the moved surface, and the
// object's reference re-expresses that hand as if the object had stayed.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

// stroke_start_times_s: straight strokes of known length at 4 in per mesh unit, 2 in/s; a move placed in
// the gap it gives between two strokes happens with the button up, and every pressed tip, mapped back
// through the object's placement at that moment, lies on the planned stroke.
TEST(ObjectMove, AMoveBetweenStrokesLeavesTheTracedStrokesOnTheMesh) {
  HandScript script;
  script.kind = HandScript::Kind::strokes;
  script.stroke_speed_in_s = 2;
  // On the unit sphere: two arcs, as polylines of 20 points (lengths by the chords).
  for (const double z : {0.3, -0.2}) {
    std::vector<Eigen::Vector3d> arc;
    const double ring = std::sqrt(1 - z * z);
    for (int i = 0; i < 20; ++i) {
      const double a = 0.08 * i;
      arc.emplace_back(ring * std::cos(a), ring * std::sin(a), z);
    }
    script.strokes.push_back(arc);
  }
  const std::vector<double> starts = stroke_start_times_s(script, 4.0);
  ASSERT_EQ(starts.size(), 3u);
  EXPECT_EQ(starts[0], 0.0);
  for (std::size_t k = 0; k < 2; ++k) {
    double length = 0;
    for (std::size_t i = 1; i < 20; ++i) length += (script.strokes[k][i] - script.strokes[k][i - 1]).norm();
    EXPECT_NEAR(starts[k + 1] - starts[k], script.approach_s + 4.0 * length / 2.0 + script.lift_s, 1e-12) << k;
  }
  ObjectMove move = object_move_quarter_turn();
  move.start_s = starts[1] - script.lift_s;
  move.duration_s = script.lift_s + script.approach_s;
  const VirtualWorld world = object_move_world(move, script);
  EXPECT_NEAR(world.script_duration_s(), starts[2], 1e-12);
  std::size_t pressed_before = 0, pressed_after = 0;
  for (double t = 0; t < starts[2]; t += 1.0 / 500) {
    const HandState hand = world.hand(t);
    const bool moving = t > move.start_s && t < move.start_s + move.duration_s;
    if (moving) {
      EXPECT_FALSE(hand.pressed) << t;
    }
    if (!hand.pressed) continue;
    ++(t < move.start_s ? pressed_before : pressed_after);
    const std::size_t k = t < starts[1] ? 0 : 1;
    const Eigen::Vector3d tip = world.tracker_from_mesh(t).inverse().apply(hand.tip);
    double nearest = INFINITY;
    for (std::size_t i = 1; i < 20; ++i) {
      const Eigen::Vector3d a = script.strokes[k][i - 1], b = script.strokes[k][i];
      const double f = std::clamp((tip - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      nearest = std::min(nearest, (a + f * (b - a) - tip).norm());
    }
    EXPECT_LT(nearest, 1e-9) << t;
  }
  EXPECT_GT(pressed_before, 100u);
  EXPECT_GT(pressed_after, 100u);
  // The object did turn between the strokes.
  EXPECT_NEAR(world.tracker_from_mesh(0).rotation.angularDistance(world.tracker_from_mesh(starts[2]).rotation),
              std::numbers::pi / 2, 1e-9);

  HandScript bad = script;
  bad.strokes[1].resize(1);
  EXPECT_THROW(stroke_start_times_s(bad, 4.0), InvalidInput);
  EXPECT_THROW(stroke_start_times_s(script, 0.0), InvalidInput);
  bad = script;
  bad.stroke_speed_in_s = -1;
  EXPECT_THROW(stroke_start_times_s(bad, 4.0), InvalidInput);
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
