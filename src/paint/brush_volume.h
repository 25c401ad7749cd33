#pragma once
// Brush volumes (paper §4.3): the region around the stylus tip that receives paint. Each shape is a signed
// distance to its surface in the brush's frame (negative inside), so containment, sweeping and candidate
// search work the same for every shape and a new one is one more subclass.

#include <Eigen/Geometry>
#include <memory>
#include <optional>

#include "core/mesh.h"

namespace scanpaint::paint {

//! Where the brush is, in mesh coordinates: the tip, and the orientation of the stylus (sensor frame to mesh
//! frame). The brush points along the stylus's +X axis.
struct BrushPose {
  Vec3f tip = Vec3f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  //! The tip force of the sample, 0..1, for the brush's pressure (Brush::pressure); negative: the pose has no
  //! force reading (a device without a force sensor, the mouse), and the brush paints as set.
  float force = -1.0f;

  Vec3f direction() const { return orientation * Vec3f::UnitX(); }
  //! A pose whose +X axis is `direction` (normalized here; the roll about it is the shortest rotation from
  //! +X). Throws InvalidInput when tip or direction is not finite or the direction is zero.
  static BrushPose pointing(const Vec3f& tip, const Vec3f& direction);
};

//! Throws InvalidInput naming `what` when the pose is not finite or its quaternion is far from unit length.
void validate_pose(const BrushPose& pose, const char* what);

class BrushVolume {
 public:
  virtual ~BrushVolume() = default;
  //! Signed Euclidean distance from p to the boundary of the volume of a brush at `pose`: < 0 inside, > 0
  //! outside. Exact for the built-in shapes.
  virtual float signed_distance(const Vec3f& p, const BrushPose& pose) const = 0;
  bool contains(const Vec3f& p, const BrushPose& pose) const { return signed_distance(p, pose) <= 0.0f; }
  //! Radius of the smallest ball about the tip that holds the volume.
  virtual float reach() const = 0;
  //! The dimension gaps are measured against when a stroke is swept in substeps (no gap exceeds a tenth of
  //! it): the smallest extent of the shape.
  virtual float size() const = 0;
  //! The radius when the volume is a ball centred on the tip: its sweep along a segment is then the exact
  //! capsule and needs no substeps. nullopt for every other shape.
  virtual std::optional<float> ball_radius() const { return std::nullopt; }
  //! An axis-aligned box holding the volume at `pose` (default: the ball of reach() about the tip).
  virtual Aabb bounds(const BrushPose& pose) const;
  //! A ball holding the volume, centred on the brush axis `axial_offset` from the tip (default: the ball of
  //! reach() about the tip). Sweeps use it to reject points before the exact test.
  struct AxialBall {
    float axial_offset;
    float radius;
  };
  virtual AxialBall enclosing_ball() const { return {0.0f, reach()}; }
};

//! Ball of `radius` centred on the tip.
class SphereVolume final : public BrushVolume {
 public:
  //! Throws InvalidInput unless radius is positive and finite.
  explicit SphereVolume(float radius);
  float signed_distance(const Vec3f& p, const BrushPose& pose) const override;
  float reach() const override { return radius_; }
  float size() const override { return 2.0f * radius_; }
  std::optional<float> ball_radius() const override { return radius_; }
  float radius() const { return radius_; }

 private:
  float radius_;
};

//! Solid cylinder of `radius` and `length`, centred on the tip, its axis along the brush direction.
class CylinderVolume final : public BrushVolume {
 public:
  //! Throws InvalidInput unless radius and length are positive and finite.
  CylinderVolume(float radius, float length);
  float signed_distance(const Vec3f& p, const BrushPose& pose) const override;
  float reach() const override;
  float size() const override;
  Aabb bounds(const BrushPose& pose) const override;

 private:
  float radius_, half_length_;
};

//! Solid cone with its apex at the tip, opening along the brush direction with half-angle `half_angle_rad`,
//! closed by a flat base at distance `height` from the apex.
class ConeVolume final : public BrushVolume {
 public:
  //! Throws InvalidInput unless 0 < half_angle_rad < pi/2 and height is positive and finite.
  ConeVolume(float half_angle_rad, float height);
  float signed_distance(const Vec3f& p, const BrushPose& pose) const override;
  float reach() const override;
  float size() const override;
  Aabb bounds(const BrushPose& pose) const override;
  AxialBall enclosing_ball() const override;
  float base_radius() const { return base_radius_; }

 private:
  float height_, base_radius_;
  float slant_length_squared_;
};

enum class BrushShapeKind { sphere, cylinder, cone };

//! The parameters of the built-in shapes (mesh units; the half-angle in degrees). Only those of `kind` are
//! used.
struct BrushShape {
  BrushShapeKind kind = BrushShapeKind::sphere;
  float radius = 1.0f;      //!< sphere and cylinder
  float length = 2.0f;      //!< cylinder
  float angle_deg = 30.0f;  //!< cone half-angle
  float height = 3.0f;      //!< cone
};

//! The shape with its size scaled by `factor` (radius, length, height; a cone's angle stays).
BrushShape scaled_shape(const BrushShape& shape, float factor);

//! Throws InvalidInput naming the parameter when one used by `shape.kind` is out of range.
std::unique_ptr<BrushVolume> make_brush_volume(const BrushShape& shape);

}  // namespace scanpaint::paint
