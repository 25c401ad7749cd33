#pragma once
// The 3D view the painter draws and the mouse acts in: the camera, the viewport in framebuffer pixels (y
// down) and what is shown. Shared by the tools (picking, dragging) and the frame drawing.

#include <algorithm>

#include "render/camera.h"

namespace scanpaint::app {

struct View {
  render::OrbitCamera camera;
  int width = 1280;
  int height = 800;
  bool wireframe = false;
  bool show_samples = true;
  bool show_brush = true;
  //! The curve network and the stroke being traced (the curve tool), and its patches tinted by label.
  bool show_curves = true;
  bool show_patches = true;

  void set_viewport(int width_px, int height_px) {
    width = std::max(width_px, 1);
    height = std::max(height_px, 1);
  }
  render::Ray pick_ray(float x_px, float y_px) const { return camera.pick_ray(x_px, y_px, width, height); }
  //! Pixels per mesh unit at the camera target's depth.
  float pixels_per_unit() const { return camera.pixels_per_unit_at_target(height); }
};

}  // namespace scanpaint::app
