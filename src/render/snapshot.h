#pragma once
// Still images of a mesh: what `scanpaint render` and the demo's headless session write.

#include <vector>

#include "render/camera.h"
#include "render/renderer.h"

namespace scanpaint::render {

struct SnapshotOptions {
  int width = 800;
  int height = 600;
  float azimuth_deg = 0.0f;
  float elevation_deg = 15.0f;
  float display_scale = 1.0f;
  //! The mesh axis drawn up; azimuth turns about it.
  UpAxis up = UpAxis::pos_y;
  bool wireframe = false;
  Rgba8 background{40, 44, 52, 255};
};

//! The frame description of this camera for a width × height target.
FrameDesc frame_for(const OrbitCamera& camera, int width, int height);
//! The camera that frames the mesh's bounds from the options' azimuth and elevation.
OrbitCamera camera_for(const Mesh& mesh, const SnapshotOptions& options);

//! Uploads the mesh, draws it once and reads the image back. Throws InvalidInput for a size that is not
//! positive or above 16384.
RgbaImage render_snapshot(Renderer& renderer, const Mesh& mesh, const SnapshotOptions& options,
                          const Overlay& overlay = {});
//! `frames` images, the azimuth stepping by 360 / frames from options.azimuth_deg; the mesh is uploaded once.
std::vector<RgbaImage> render_turntable(Renderer& renderer, const Mesh& mesh, const SnapshotOptions& options,
                                        int frames);

}  // namespace scanpaint::render
