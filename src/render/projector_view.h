#pragma once
// The projector view: the painted mesh as a calibrated projector sees it, so that projecting the image puts
// the paint on the physical object. The mesh is drawn unlit (its colours as they are, no specular) and
// undistorted through a pinhole with the projector's focal lengths into a larger image (a margin that holds
// every pixel the distortion reaches), then each projector pixel takes the colour of its undistorted
// position (a remap table computed once per projector, bilinear). Black where the object is not.

#include <Eigen/Core>
#include <vector>

#include "core/mesh.h"
#include "core/transform.h"
#include "projector/camera_model.h"
#include "render/renderer.h"

namespace scanpaint::render {

//! The OpenGL projection (GL eye coordinates to clip) of an undistorted pinhole with these intrinsics for a
//! width × height image whose pixel (0, 0) is the centre of the top-left pixel (rows read top first, as
//! Renderer::read_pixels gives them). With projector_eye_from_tracker as the view, the point X lands where
//! fx·X/Z + cx, fy·Y/Z + cy says.
Eigen::Matrix4f projector_projection(double fx, double fy, double cx, double cy, int width, int height, float near_plane,
                                     float far_plane);
//! The view matrix: tracker coordinates to GL eye coordinates (the projector frame with Y and Z negated).
Eigen::Matrix4f projector_eye_from_tracker(const projector::ProjectorModel& model);

class ProjectorView {
 public:
  //! Throws InvalidInput for a model whose size is not positive, or whose distortion folds inside the image.
  explicit ProjectorView(const projector::ProjectorModel& model);

  const projector::ProjectorModel& model() const { return model_; }
  //! The size of the undistorted render (the projector's image plus the margin).
  int undistorted_width() const { return width_; }
  int undistorted_height() const { return height_; }
  //! The principal point in the undistorted render (the projector's, shifted by the margin).
  double undistorted_cx() const { return cx_; }
  double undistorted_cy() const { return cy_; }

  //! The frame that draws `mesh` (placed by mesh_from_tracker: p_mesh = M p_tracker) undistorted, unlit, on
  //! black. Near and far planes follow the mesh's bounds.
  FrameDesc undistorted_frame(const Mesh& mesh, const Similarity& mesh_from_tracker) const;
  //! The same for a mesh with these bounds (mesh coordinates).
  FrameDesc undistorted_frame(const Aabb& mesh_bounds, const Similarity& mesh_from_tracker) const;
  //! The projector's image from an undistorted render (undistorted_width × undistorted_height).
  RgbaImage distort(const RgbaImage& undistorted) const;
  //! Uploads a copy of the mesh without specular terms, draws it and returns the projector's image.
  RgbaImage render(Renderer& renderer, const Mesh& mesh, const Similarity& mesh_from_tracker) const;

 private:
  projector::ProjectorModel model_;
  int width_ = 0, height_ = 0;
  double cx_ = 0, cy_ = 0;  //!< the principal point in the undistorted render
  //! Per projector pixel, where to sample the undistorted render (x, y; NaN: outside, black).
  std::vector<Eigen::Vector2f> source_;
};

}  // namespace scanpaint::render
