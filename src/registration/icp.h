#pragma once
// ICP (Besl and McKay) of stylus samples in tracker space to a mesh's surface: every iteration pairs each
// sample with its closest point on the triangles (not only the vertices) and solves for the similarity
// that best aligns the pairs. Samples taken while the stylus was lifted are kept from biasing the result by
// iteratively reweighted least squares with Tukey's biweight, whose cut-off follows the median residual.
//
// Two metrics: point-to-plane (default; converges in a handful of iterations near the solution) and
// point-to-point (Horn's method on the pairs each iteration, the paper's variant).
//
// icp(...) is the one-shot form; Registrar keeps the mesh's spatial structures (Embree BVH, face normals,
// surface moments) between registrations and re-registers quickly from its last transform after the object
// was nudged.

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/mesh.h"
#include "core/progress.h"
#include "core/transform.h"
#include "registration/point_index.h"
#include "spatial/surface_query.h"

namespace scanpaint::registration {

//! When to stop iterating. A run that hits max_iterations first reports converged = false.
struct IcpConvergence {
  int max_iterations = 50;
  //! Converged when one step rotates less than this, moves less than translation_relative times the mesh
  //! diagonal and changes the scale by less than scale_relative.
  double rotation_rad = 1e-5;
  double translation_relative = 1e-5;
  double scale_relative = 1e-5;
  //! ... or when the robust RMS residual changes by less than this fraction between iterations.
  double relative_rms = 1e-9;
};

enum class IcpMetric { point_to_plane, point_to_point };

struct IcpOptions {
  IcpMetric metric = IcpMetric::point_to_plane;
  //! Solve for the scale as well (a similarity); false keeps the initial transform's scale (rigid steps).
  bool estimate_scale = true;
  IcpConvergence convergence;
  //! Tukey cut-off in robust standard deviations (1.4826 x median residual): 4.685 is 95% efficient under
  //! Gaussian noise, and samples beyond it (a lifted stylus) get weight zero.
  double robust_cutoff = 4.685;
  //! Floor of the cut-off as a fraction of the mesh diagonal, so exact data does not shrink it to rounding.
  double min_cutoff_relative = 1e-5;
  //! Samples farther than this from the surface (mesh units) never pair up; infinity = no limit.
  double max_correspondence_distance = std::numeric_limits<double>::infinity();
  //! Caps on one step, so a far-off start cannot overshoot wildly (radians, relative scale).
  double max_step_rotation_rad = 0.35;
  double max_step_scale = 0.1;
  //! The scale stays within this fraction of the initial transform's (a start from pairs or units is
  //! never off by more); the scale is only solved for once the rigid steps have become small.
  double max_scale_change = 0.25;
  //! Split the closest-point queries across threads (TBB).
  bool parallel = true;
  const Progress* progress = nullptr;
};

struct IcpResult {
  Similarity mesh_from_tracker;
  //! RMS distance to the surface of the inliers, in tracker units (mesh distance / scale).
  double rms = 0;
  //! The same in mesh units.
  double rms_mesh = 0;
  //! Fraction of the samples within inlier_distance of the surface.
  double inlier_fraction = 0;
  //! The final robust cut-off (mesh units): samples beyond it were rejected.
  double inlier_distance = 0;
  int iterations = 0;
  bool converged = false;
};

//! Per-sample distance from a transformed sample to the surface (mesh units), as used for ICP scoring.
//! Samples with no surface within max_distance get +infinity.
std::vector<double> surface_distances(const spatial::SurfaceQuery& surface, std::span<const Vec3d> samples_tracker,
                                      const Similarity& mesh_from_tracker,
                                      double max_distance = std::numeric_limits<double>::infinity());

class Registrar {
 public:
  //! Builds the spatial structures of mesh (keep the mesh alive and unmoved). Throws InvalidInput when the
  //! mesh has no triangle of positive area or an index is out of range.
  explicit Registrar(const Mesh& mesh);
  ~Registrar();
  Registrar(const Registrar&) = delete;
  Registrar& operator=(const Registrar&) = delete;

  //! ICP from `initial`. Throws InvalidInput for fewer than 3 samples, a non-finite sample or a bad option;
  //! not converging is reported in the result, not thrown. When distances is non-null it receives each
  //! sample's distance to the surface (mesh units, +infinity if unpaired) at the returned transform.
  IcpResult icp(std::span<const Vec3d> samples_tracker, const Similarity& initial, const IcpOptions& options = {},
                std::vector<double>* distances = nullptr) const;

  //! ICP against the surface summary (see summary_points) instead of the triangles: each sample pairs with
  //! the nearest summary point and that point's face normal. Its cost does not depend on the mesh's size,
  //! its accuracy is that of the summary's spacing: for the broad search of automatic alignment, to be
  //! finished by icp(). Runs max_iterations (or until the steps are below the convergence thresholds);
  //! distances as icp(), to the summary: point-to-point, the distance to the nearest summary point;
  //! point-to-plane, to that point's disc (its tangent plane within summary_spacing() of it), which follows
  //! the triangles up to the curvature across a disc rather than the spacing. Throws as icp().
  IcpResult icp_on_summary(std::span<const Vec3d> samples_tracker, const Similarity& initial,
                           const IcpOptions& options = {}, std::vector<double>* distances = nullptr) const;

  //! Quick re-registration after the object was nudged: ICP from the last accepted transform (see
  //! set_current). Updates the current transform to the result. Throws InvalidInput when there is no
  //! current transform, or as icp().
  IcpResult reregister(std::span<const Vec3d> samples_tracker, const IcpOptions& options = {});

  void set_current(const Similarity& mesh_from_tracker) { current_ = mesh_from_tracker; }
  const std::optional<Similarity>& current() const { return current_; }

  //! The mesh's positions moved (displacement): refit the BVH and recompute the normals and moments.
  void refit();

  const Mesh& mesh() const { return mesh_; }
  const spatial::SurfaceQuery& surface() const { return *surface_; }
  //! Unit normal of each triangle (zero for degenerate ones).
  std::span<const Vec3f> face_normals() const { return face_normals_; }
  float diagonal() const { return diagonal_; }
  //! Area-weighted centroid and second central moment (covariance) of the surface.
  const Vec3d& surface_centroid() const { return surface_centroid_; }
  const Eigen::Matrix3d& surface_covariance() const { return surface_covariance_; }
  //! Points of the surface summary: kSummaryPoints spread by area (systematic sampling along the faces,
  //! one point per 1/kSummaryPoints of the area, at a pseudo-random place in its triangle; a small triangle
  //! may get none, a large one several), with the unit normal of the triangle each lies on.
  static constexpr std::size_t kSummaryPoints = 16384;
  std::span<const Vec3f> summary_points() const { return summary_points_; }
  std::span<const Vec3f> summary_normals() const { return summary_normals_; }
  //! The square root of the surface's area per summary point (mesh units): its typical spacing.
  double summary_spacing() const { return summary_spacing_; }
  //! Mean area of the triangles of positive area (mesh units squared).
  double mean_triangle_area() const { return mean_triangle_area_; }

 private:
  void compute_surface_data();

  const Mesh& mesh_;
  std::unique_ptr<spatial::SurfaceQuery> surface_;
  std::vector<Vec3f> face_normals_;
  float diagonal_ = 0;
  Vec3d surface_centroid_ = Vec3d::Zero();
  Eigen::Matrix3d surface_covariance_ = Eigen::Matrix3d::Zero();
  double mean_triangle_area_ = 0;
  std::vector<Vec3f> summary_points_;
  std::vector<Vec3f> summary_normals_;
  PointIndex summary_index_;
  double summary_spacing_ = 0;
  std::optional<Similarity> current_;
};

//! One-shot ICP: builds the spatial structures, runs Registrar::icp and discards them. Throws as
//! Registrar's constructor and Registrar::icp.
IcpResult icp(const Mesh& mesh, std::span<const Vec3d> samples_tracker, const Similarity& initial,
              const IcpOptions& options = {});

}  // namespace scanpaint::registration
