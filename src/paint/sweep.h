#pragma once
// The volume a brush sweeps between two successive tracker samples (paper §4.2: samples are joined by linear
// strokes so that paint goes on without gaps at any stylus speed). The tip moves along the segment and the
// orientation turns along the shortest arc (slerp), both with one parameter s in [0, 1].
//
// A ball sweeps the exact capsule (a cylinder with spherical caps). Any other shape is sampled at substeps
// close enough that no point of the brush moves more than a tenth of the brush's size() from one substep to
// the next, so no gap in the swept volume is wider than that.

#include <vector>

#include "paint/brush_volume.h"

namespace scanpaint::paint {

class BrushSweep {
 public:
  BrushSweep() = default;
  //! As assign().
  BrushSweep(const BrushVolume& volume, const BrushPose& from, const BrushPose& to) { assign(volume, from, to); }

  //! Sets up the sweep from `from` to `to`; from == to is the brush at one pose (a stroke's first sample).
  //! `volume` must outlive the sweep. Buffers are reused, so re-assigning allocates nothing in steady state.
  void assign(const BrushVolume& volume, const BrushPose& from, const BrushPose& to);

  //! The brush pose at parameter s (tip lerped, orientation slerped).
  BrushPose pose_at(float s) const;
  //! pose_at(s).tip.
  Vec3f tip_at(float s) const { return from_.tip + s * segment_; }
  //! pose_at(s).direction(), from a precomputed decomposition of the rotation (cheaper than a slerp).
  Vec3f direction_at(float s) const;
  //! An upper bound, in radians, on the angle between direction_at(s) and from().direction() for any s.
  float direction_turn_bound() const { return turn_angle_; }

  struct Hit {
    float s = 0;             //!< parameter of the governing pose
    float tip_distance = 0;  //!< distance from the point to that pose's tip
  };
  //! True when p is inside the swept volume. hit then names the governing pose: of the poses of the sweep
  //! that contain p, the one whose tip is nearest p (the earliest on a tie). For the capsule that is the
  //! point of the tip's path nearest p.
  bool contains(const Vec3f& p, Hit& hit) const;

  //! Boxes whose union holds the whole swept volume, each a few brush sizes across (for candidate searches).
  const std::vector<Aabb>& covering_boxes() const { return boxes_; }
  //! Number of substep intervals (0 for a ball, whose sweep is exact, and for a single pose).
  int substeps() const { return substeps_; }
  //! The largest distance any point of the brush moves between successive substeps (0 when exact).
  float max_gap() const { return max_gap_; }
  const BrushVolume& volume() const { return *volume_; }
  const BrushPose& from() const { return from_; }
  const BrushPose& to() const { return to_; }

 private:
  void set_up_direction(const Eigen::Quaternionf& q0, const Eigen::Quaternionf& q1);
  bool contains_capsule(const Vec3f& p, Hit& hit) const;
  bool contains_substeps(const Vec3f& p, Hit& hit) const;

  const BrushVolume* volume_ = nullptr;
  BrushPose from_, to_;
  float reach_ = 0, reach_squared_ = 0;
  float ball_radius_squared_ = -1;  // < 0: not a ball
  Vec3f segment_ = Vec3f::Zero();
  float segment_length_squared_ = 0;
  int substeps_ = 0;
  float max_gap_ = 0;
  // direction_at(s) = dir_axis_ + dir_cos_ cos(s turn) + dir_sin_ sin(s turn) (Rodrigues' formula).
  float turn_angle_ = 0;
  Vec3f dir_axis_ = Vec3f::Zero(), dir_cos_ = Vec3f::UnitX(), dir_sin_ = Vec3f::Zero();
  std::vector<BrushPose> stations_;  // substeps_ + 1 poses at s = k / substeps_
  std::vector<Vec3f> ball_centres_;  // of the volume's enclosing ball at each station
  float ball_radius_squared_slack_ = 0;
  std::vector<Aabb> boxes_;
};

}  // namespace scanpaint::paint
