#pragma once
// A similarity transform (uniform scale, rotation, translation): how tracker space maps into mesh space.
// p_mesh = scale * R * p_tracker + t.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace scanpaint {

struct Similarity {
  double scale = 1.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * (rotation * p) + translation; }
  //! Rotates a direction (no scale, no translation).
  Eigen::Vector3d apply_direction(const Eigen::Vector3d& d) const { return rotation * d; }
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = scale * rotation.toRotationMatrix();
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
  Similarity inverse() const {
    Similarity inv;
    inv.scale = 1.0 / scale;
    inv.rotation = rotation.conjugate();
    inv.translation = -(inv.scale * (inv.rotation * translation));
    return inv;
  }
  //! (this ∘ other)(p) = this(other(p)).
  Similarity operator*(const Similarity& other) const {
    Similarity out;
    out.scale = scale * other.scale;
    out.rotation = (rotation * other.rotation).normalized();
    out.translation = apply(other.translation);
    return out;
  }
  //! Decomposes a 4x4 similarity matrix; throws InvalidInput if it is not one (shear, non-uniform scale,
  //! reflection, a bad last row, NaN) within tolerance.
  static Similarity from_matrix(const Eigen::Matrix4d& m, double tolerance = 1e-6);
};

}  // namespace scanpaint
