#pragma once
// What the virtual Fastrak measures: the physical object (the mesh placed in a hidden tracker frame, in
// inches), an optional sensor fixed to it, and a hand that moves the stylus by a script. Everything is a
// deterministic function of the script time, so a test can ask for the truth at any moment.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>
#include <vector>

#include "core/mesh.h"
#include "core/sampling.h"
#include "core/transform.h"
#include "tracking/pose.h"

namespace scanpaint::tracking {

//! Where the stylus is and how it is held: the physical tip in the tracker frame (inches), the sensor's
//! rotation (sensor → tracker; the stylus points along +X), the button.
struct HandState {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  bool pressed = false;
};

struct HandScript {
  enum class Kind { idle, scan, pairs, strokes, pivot };
  Kind kind = Kind::idle;
  //! scan: this many random surface points (uniform by area), each held for scan_point_s, button held.
  std::size_t scan_count = 0;
  double scan_point_s = 1.0 / 120;
  //! scan: this share of the points are taken with the tip lifted 0.1–1 in off the surface.
  double lift_fraction = 0;
  //! pairs: touch each vertex for dwell_s (button held), lifted for approach_s before and lift_s after.
  std::vector<std::uint32_t> pair_vertices;
  double approach_s = 0.3;
  double dwell_s = 0.5;
  double lift_s = 0.2;
  //! strokes: polylines on the mesh (mesh coordinates), traced at stroke_speed_in_s with the button held.
  std::vector<std::vector<Eigen::Vector3d>> strokes;
  double stroke_speed_in_s = 3.0;
  //! pivot: the tip stays in a divot for pivot_s while the stylus swings up to 35 degrees around it.
  double pivot_s = 0;
  //! The stylus leans up to this far from the surface normal.
  double max_tilt_deg = 30;
  //! How far the tip hovers above the surface between touches and when idle (inches).
  double hover_in = 1.0;
};

//! A scripted move of the object, its sensor with it: from start_s over duration_s it turns by turn_deg about
//! `axis` through its centre and shifts by shift_in (tracker frame, inches), easing in and out, then stays.
struct ObjectMove {
  double start_s = 0;
  double duration_s = 1;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double turn_deg = 0;
  Eigen::Vector3d shift_in = Eigen::Vector3d::Zero();
};

struct WorldOptions {
  //! The object (with its sensor) jumps to a new random pose every move_interval_s (for pairs: before each
  //! touch, while the tip is lifted). Rotations up to 25 degrees about its centre, shifts up to 2 in.
  bool move_object = false;
  double move_interval_s = 1.5;
  std::uint64_t seed = 1;
  //! Applied after the random jumps, when set. The hand's script follows the object (it touches the surface
  //! where the object is at the time).
  std::optional<ObjectMove> scripted_move;
};

//! STROKES.csv: a header "stroke,x,y,z", then one point a line in mesh coordinates; consecutive lines with
//! the same stroke id form one stroke. Throws IoError naming the file and line (bad header, column count,
//! numbers, a stroke of one point, a stroke id that reappears after another stroke).
std::vector<std::vector<Eigen::Vector3d>> parse_strokes_csv(std::string_view text, const std::filesystem::path& name);
std::vector<std::vector<Eigen::Vector3d>> read_strokes_csv(const std::filesystem::path& path);

//! When each stroke of a strokes script starts, for an object placed at `inches_per_mesh_unit`: stroke k
//! hovers for approach_s from starts[k], is traced at stroke_speed_in_s with the button held, then hovers
//! for lift_s until starts[k + 1]; the last element is the script's end. (A scripted object move between
//! strokes k - 1 and k fits in [starts[k] - lift_s, starts[k] + approach_s].) Throws InvalidInput for a
//! stroke of fewer than two points, a non-finite point, or a non-positive speed or scale.
std::vector<double> stroke_start_times_s(const HandScript& script, double inches_per_mesh_unit);

//! A random placement of the mesh in the tracker frame: a uniformly random rotation, the object's centre
//! 12–24 in from the source in its +X hemisphere, scaled by inches_per_mesh_unit. Returns mesh_from_tracker.
Similarity random_placement(const Mesh& mesh, double inches_per_mesh_unit, std::uint64_t seed);

class VirtualWorld {
 public:
  //! Throws InvalidInput for an empty mesh, a pair vertex out of range or unreferenced, strokes with
  //! non-finite points, a non-positive time or speed, or a mesh_from_tracker with a non-positive scale.
  VirtualWorld(Mesh mesh, const Similarity& mesh_from_tracker, HandScript script, WorldOptions options = {});

  //! The hand at script time t (seconds since the host first asked for data).
  HandState hand(double t_s) const;
  //! The pose of the sensor fixed to the object (tracker frame, inches).
  RigidPose object_sensor(double t_s) const;
  //! Where the mesh is at time t (the hidden placement, moved if the object moves).
  Similarity tracker_from_mesh(double t_s) const;
  //! The hidden truth at time 0: tracker → mesh.
  const Similarity& mesh_from_tracker() const { return mesh_from_tracker_; }
  //! When the script ends (the hand idles afterwards); 0 for idle.
  double script_duration_s() const { return duration_s_; }
  const Mesh& mesh() const { return mesh_; }
  const HandScript& script() const { return script_; }
  //! The scan's points (mesh frame), in the order they are touched.
  const std::vector<SurfacePoint>& scan_points() const { return scan_points_; }

 private:
  RigidPose object_motion(double t_s) const;  // tracker frame, about the object's centre
  RigidPose random_motion(double t_s) const;  // the move_object jumps alone
  HandState idle(double t_s) const;
  Eigen::Quaterniond holding(const Eigen::Vector3d& direction, double roll_rad) const;
  Eigen::Vector3d vertex_normal(std::uint32_t v) const;

  Mesh mesh_;
  Similarity mesh_from_tracker_;
  Similarity tracker_from_mesh0_;
  HandScript script_;
  WorldOptions options_;
  std::vector<SurfacePoint> scan_points_;
  std::vector<Eigen::Quaterniond> scan_tilts_;  // per scan point / pair: a lean away from the normal
  std::vector<double> scan_lifts_in_;
  std::vector<Eigen::Vector3d> stroke_normals_;  // per stroke point, flattened
  std::vector<double> stroke_starts_s_;
  Eigen::Vector3d centre_mesh_ = Eigen::Vector3d::Zero();
  double radius_in_ = 1;
  Eigen::Vector3d sensor_in_mesh_ = Eigen::Vector3d::Zero();
  double duration_s_ = 0;
};

}  // namespace scanpaint::tracking
