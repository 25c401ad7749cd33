#pragma once
// The projector's image on the GPU, for the painter's live projector window and the headless demo. The
// mesh (in the projector's colours: projector/projector_colors.h) is drawn unlit through the projector's
// pinhole into an undistorted target a little larger than the image (ProjectorView's size and principal
// point, so that every pixel the lens reaches is drawn), then a full-screen pass finds, for each projector
// pixel, its undistorted position through the inverse of the Brown–Conrady model (Newton's method in the
// fragment shader, in float, as ProjectorModel::undistort does in double) and samples the undistorted target
// there bilinearly (four texel fetches, as ProjectorView::distort does on the CPU). Black where the object
// is not, and where the model cannot be inverted.
//
// It is a Renderer, so that MeshSync sends it only what changed: upload_mesh sends positions, colours and
// triangles (normals and coefficients are not needed unlit and not sent); upload_ranges sends positions and
// colours. draw() takes the undistorted frame (ProjectorView::undistorted_frame, or frame_for below) and
// ignores the overlay. Every GL object is made in the context current at construction, which must be
// current whenever it is used.

#include <memory>

#include "core/transform.h"
#include "projector/camera_model.h"
#include "render/projector_view.h"
#include "render/renderer.h"

namespace scanpaint::render {

class GlProjectorRenderer final : public Renderer {
 public:
  //! Throws InvalidInput as ProjectorView (a bad size, a distortion that folds inside the image), GlError
  //! without an OpenGL 3.3 core context or when a shader does not compile.
  explicit GlProjectorRenderer(const projector::ProjectorModel& model);
  ~GlProjectorRenderer() override;
  GlProjectorRenderer(const GlProjectorRenderer&) = delete;
  GlProjectorRenderer& operator=(const GlProjectorRenderer&) = delete;

  const ProjectorView& view() const;
  //! The undistorted frame of the uploaded mesh placed by mesh_from_tracker (p_mesh = M p_tracker), its
  //! near and far planes from the bounds of the last full upload.
  FrameDesc frame_for(const Similarity& mesh_from_tracker) const;
  //! draw(frame_for(mesh_from_tracker), {}).
  void draw_object(const Similarity& mesh_from_tracker);

  void upload_mesh(const Mesh& mesh) override;
  void upload_ranges(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) override;
  //! Throws InvalidInput unless the frame has the undistorted size.
  void draw(const FrameDesc& frame, const Overlay& overlay) override;
  //! The projector's image of the last draw, top row first (model width × height).
  RgbaImage read_pixels() override;
  //! The undistorted render of the last draw, top row first (undistorted width × height).
  RgbaImage read_undistorted();
  const UploadCounters& counters() const override;
  std::string description() const override;

  //! Copies the last image to the current context's default framebuffer (a window's back buffer) of
  //! width × height pixels, scaled (bilinear) when that is not the projector's size, black around nothing.
  void present(int width, int height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scanpaint::render
