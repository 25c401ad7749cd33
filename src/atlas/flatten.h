#pragma once
// Conformal flattening of one chart (least squares conformal maps, Lévy et al. 2002) and the stretch of a
// parameterization (Sander et al. 2001, "Texture mapping progressive meshes").

#include <vector>

#include "atlas/charts.h"
#include "core/mesh.h"

namespace scanpaint::atlas {

struct Flattening {
  //! One point per local vertex of the chart, in mesh units (the chart's UV area equals its surface area).
  std::vector<Eigen::Vector2d> uv;
  //! Faces of non-zero surface area whose UV triangle is clockwise or of zero area.
  std::size_t flipped = 0;
  //! True when two boundary edges of the chart cross in UV (the chart overlaps itself).
  bool boundary_crosses = false;
  //! False when the sparse solve failed and the chart was projected onto its mean plane instead.
  bool solved = true;
  bool valid() const { return flipped == 0 && !boundary_crosses; }
};

//! LSCM with two pinned vertices far apart, solved through the normal equations (Eigen SimplicialLDLT), then
//! scaled so that UV area equals surface area. A single triangle is laid out exactly. Checks flips and
//! boundary crossings.
Flattening flatten_chart(const Mesh& mesh, const ChartMesh& chart);

//! Sander's stretch of one triangle mapped from 3D points q to UV points p: the L2 stretch (root mean square
//! of the singular values of the Jacobian from UV to 3D) and the L-infinity stretch (the larger singular
//! value). Both 1 for an isometry; infinite for a flipped or degenerate UV triangle.
struct TriangleStretch {
  double l2 = 0;
  double linf = 0;
};
TriangleStretch triangle_stretch(const Vec3d& q0, const Vec3d& q1, const Vec3d& q2, const Eigen::Vector2d& p0,
                                 const Eigen::Vector2d& p1, const Eigen::Vector2d& p2);

//! Sander's L2 stretch of a chart (area-weighted root mean square over its faces of the non-degenerate ones)
//! and the worst L-infinity stretch, with UVs in mesh units.
struct ChartStretch {
  double l2 = 1;
  double linf = 1;
  double area = 0;  //!< surface area of the chart
  double l2_squared_area = 0;  //!< sum over faces of area * l2^2 (to combine charts)
};
ChartStretch chart_stretch(const Mesh& mesh, const ChartMesh& chart, const std::vector<Eigen::Vector2d>& uv);

}  // namespace scanpaint::atlas
