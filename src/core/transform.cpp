#include "core/transform.h"

#include <Eigen/LU>
#include <cmath>
#include <sstream>
#include <string>

#include "core/errors.h"

namespace scanpaint {

Similarity Similarity::from_matrix(const Eigen::Matrix4d& m, double tolerance) {
  if (!m.allFinite()) throw InvalidInput("similarity matrix has a non-finite entry");
  if (!(tolerance >= 0.0)) throw InvalidInput("similarity tolerance must be non-negative");
  const Eigen::RowVector4d last_row = m.row(3);
  if ((last_row - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance) {
    std::ostringstream out;
    out << "similarity matrix has last row (" << last_row << "), expected (0 0 0 1)";
    throw InvalidInput(out.str());
  }
  const Eigen::Matrix3d linear = m.topLeftCorner<3, 3>();
  const double det = linear.determinant();
  if (!(det > 0.0)) {
    throw InvalidInput(det < 0.0 ? "similarity matrix is a reflection (negative determinant)"
                                 : "similarity matrix is singular (zero scale)");
  }
  const double scale = std::cbrt(det);
  const Eigen::Matrix3d rotation = linear / scale;
  // Relative to the scale, so the check means the same for a matrix in millimetres or in metres.
  const double orthogonality_error =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality_error > tolerance) {
    std::ostringstream out;
    out << "matrix is not a similarity (shear or non-uniform scale): |R^T R - I| = " << orthogonality_error
        << " exceeds tolerance " << tolerance;
    throw InvalidInput(out.str());
  }
  Similarity out;
  out.scale = scale;
  out.rotation = Eigen::Quaterniond(rotation).normalized();
  out.translation = m.topRightCorner<3, 1>();
  return out;
}

}  // namespace scanpaint
