#include "render/snapshot.h"

#include <cmath>
#include <string>
#include <utility>

#include "core/errors.h"

namespace scanpaint::render {

namespace {
void check_size(const SnapshotOptions& options) {
  constexpr int kMaxSide = 16384;
  if (options.width <= 0 || options.height <= 0 || options.width > kMaxSide || options.height > kMaxSide)
    throw InvalidInput("image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                       " must be between 1 and " + std::to_string(kMaxSide) + " on each side");
  // A NaN angle or scale draws nothing at all: refuse it rather than write a blank image.
  for (const auto& [name, value] : {std::pair{"azimuth", options.azimuth_deg}, std::pair{"elevation", options.elevation_deg},
                                    std::pair{"display scale", options.display_scale}}) {
    if (!std::isfinite(value)) throw InvalidInput(std::string("view ") + name + " " + std::to_string(value) + " is not finite");
  }
}
}  // namespace

FrameDesc frame_for(const OrbitCamera& camera, int width, int height) {
  FrameDesc frame;
  frame.width = width;
  frame.height = height;
  frame.model = camera.model();
  frame.view = camera.view();
  frame.projection = camera.projection(static_cast<float>(width) / static_cast<float>(height));
  return frame;
}

OrbitCamera camera_for(const Mesh& mesh, const SnapshotOptions& options) {
  OrbitCamera camera;
  camera.up = options.up;
  camera.frame(bounds(mesh));
  camera.azimuth_deg = options.azimuth_deg;
  camera.elevation_deg = options.elevation_deg;
  camera.display_scale = options.display_scale;
  return camera;
}

RgbaImage render_snapshot(Renderer& renderer, const Mesh& mesh, const SnapshotOptions& options,
                          const Overlay& overlay) {
  check_size(options);
  renderer.upload_mesh(mesh);
  FrameDesc frame = frame_for(camera_for(mesh, options), options.width, options.height);
  frame.wireframe = options.wireframe;
  frame.background = options.background;
  renderer.draw(frame, overlay);
  return renderer.read_pixels();
}

std::vector<RgbaImage> render_turntable(Renderer& renderer, const Mesh& mesh, const SnapshotOptions& options,
                                        int frames) {
  check_size(options);
  if (frames <= 0 || frames > 3600) throw InvalidInput("turntable frame count " + std::to_string(frames) +
                                                       " must be between 1 and 3600");
  renderer.upload_mesh(mesh);
  OrbitCamera camera = camera_for(mesh, options);
  std::vector<RgbaImage> images;
  images.reserve(static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i) {
    camera.azimuth_deg = options.azimuth_deg + 360.0f * static_cast<float>(i) / static_cast<float>(frames);
    FrameDesc frame = frame_for(camera, options.width, options.height);
    frame.wireframe = options.wireframe;
    frame.background = options.background;
    renderer.draw(frame, {});
    images.push_back(renderer.read_pixels());
  }
  return images;
}

}  // namespace scanpaint::render
