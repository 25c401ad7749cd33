#pragma once
// A recorded tracker session for the live-path tests: a stylus tracing two strokes over the unit sphere
// (support/test_meshes.h icosphere), the mesh placed in the tracker frame by a fixed similarity, and a
// sensor fixed to the object (station 2). The object either stays still or moves, stylus and sensor
// together, by a time-varying rigid motion. Per cycle the reference sample comes first, then the stylus's,
// with the same time stamp.

#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <vector>

#include "core/transform.h"
#include "tracking/pose.h"

namespace scanpaint::paint::live_test {


//! Tracker → mesh: scale 2, a turn and a shift (the registration of the session).
inline Similarity mesh_from_tracker() {
  Similarity m;
  m.scale = 2.0;
  m.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  m.translation = Eigen::Vector3d(0.5, -1.0, 2.0);
  return m;
}

struct SessionOptions {
  bool object_moves = false;
  //! Cycles [first, last) send no reference sample (a covered or unplugged sensor).
  std::optional<std::pair<int, int>> reference_gap;
  //! Cycles [first, last) keep the object where it was in cycle first - 1 (it moves again afterwards).
  std::optional<std::pair<int, int>> object_rests;
  bool with_reference = true;
  double dt_s = 0.01;
  //! Tracker → mesh of the session (what a registration would find).
  Similarity placement = mesh_from_tracker();
};

//! The object's motion at time t (tracker frame): a turn growing with t about a tilted axis through a point
//! near the object, and a drift; identity at t = 0.
inline tracking::RigidPose object_motion(double t_s) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.9 * t_s, axis));
  const Eigen::Vector3d centre(-0.3, 0.6, -0.9);
  const Eigen::Vector3d drift(0.8 * t_s, -0.5 * t_s, 0.3 * std::sin(3 * t_s));
  return {centre + drift - turn * centre, turn};
}

//! Where the object's sensor sits at rest (tracker frame).
inline tracking::RigidPose sensor_at_rest() {
  return {Eigen::Vector3d(0.9, -0.4, -1.2), Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0.2, 1, -0.3).normalized()))};
}

struct StylusInMesh {
  Eigen::Vector3d tip;
  Eigen::Vector3d direction;
  bool pressed;
};

//! The stylus in mesh coordinates: two pressed strokes (30 and 20 samples) pointing at the centre, with
//! released samples before, between and after.
inline std::vector<StylusInMesh> stylus_path() {
  const auto at = [](double a, double b) {
    return Eigen::Vector3d(std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b));
  };
  std::vector<StylusInMesh> out;
  for (int i = 0; i < 3; ++i) out.push_back({1.3 * at(0, 0), -at(0, 0), false});
  for (int i = 0; i < 30; ++i) out.push_back({1.02 * at(0.03 * i, 0.1 + 0.01 * i), -at(0.03 * i, 0.1 + 0.01 * i), true});
  for (int i = 0; i < 4; ++i) out.push_back({1.3 * at(1, 1), -at(1, 1), false});
  for (int i = 0; i < 20; ++i) out.push_back({1.04 * at(2.0, -0.5 + 0.05 * i), -at(2.0, -0.5 + 0.05 * i), true});
  for (int i = 0; i < 2; ++i) out.push_back({1.3 * at(0, 0), -at(0, 0), false});
  return out;
}

//! The session's samples: per cycle k (t = k·dt) the reference (station 2, unless in the gap or without a
//! reference) and the stylus (station 1). `pressed_override` (when given, per cycle) replaces the button.
inline std::vector<tracking::PoseSample> session(const SessionOptions& o,
                                                 const std::vector<bool>* pressed_override = nullptr) {
  const Similarity tracker_from_mesh = o.placement.inverse();
  const std::vector<StylusInMesh> path = stylus_path();
  std::vector<tracking::PoseSample> out;
  for (std::size_t k = 0; k < path.size(); ++k) {
    const double t = o.dt_s * static_cast<double>(k);
    const int cycle = static_cast<int>(k);
    const bool resting = o.object_rests && cycle >= o.object_rests->first && cycle < o.object_rests->second;
    const double t_motion = resting ? o.dt_s * (o.object_rests->first - 1) : t;
    const tracking::RigidPose motion = o.object_moves ? object_motion(t_motion) : tracking::RigidPose{};
    const bool in_gap = o.reference_gap && cycle >= o.reference_gap->first && cycle < o.reference_gap->second;
    if (o.with_reference && !in_gap) {
      const tracking::RigidPose sensor = motion * sensor_at_rest();
      tracking::PoseSample r;
      r.t_s = t;
      r.station = 2;
      r.position = sensor.position;
      r.orientation = sensor.orientation;
      out.push_back(r);
    }
    const Eigen::Quaterniond in_mesh = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), path[k].direction);
    const tracking::RigidPose at_rest{tracker_from_mesh.apply(path[k].tip),
                                      (tracker_from_mesh.rotation * in_mesh).normalized()};
    const tracking::RigidPose stylus = motion * at_rest;
    tracking::PoseSample s;
    s.t_s = t;
    s.station = 1;
    s.position = stylus.position;
    s.orientation = stylus.orientation;
    s.pressed = pressed_override ? (*pressed_override)[k] : path[k].pressed;
    out.push_back(s);
  }
  return out;
}

}  // namespace scanpaint::paint::live_test
