#include "render/projector_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/errors.h"

namespace scanpaint::render {

Eigen::Matrix4f projector_projection(double fx, double fy, double cx, double cy, int width, int height, float near_plane,
                                     float far_plane) {
  // x_ndc = (2u + 1) / width - 1 and y_ndc = 1 - (2v + 1) / height for u = fx X/Z + cx, v = fy Y/Z + cy, with
  // GL eye coordinates (X, -Y, -Z) and w = Z.
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2 * fx / width;
  p(0, 2) = 1 - (2 * cx + 1) / width;
  p(1, 1) = 2 * fy / height;
  p(1, 2) = (2 * cy + 1) / height - 1;
  p(2, 2) = -(double(far_plane) + near_plane) / (double(far_plane) - near_plane);
  p(2, 3) = -2.0 * far_plane * near_plane / (double(far_plane) - near_plane);
  p(3, 2) = -1;
  return p.cast<float>();
}

Eigen::Matrix4f projector_eye_from_tracker(const projector::ProjectorModel& model) {
  Eigen::Matrix4d flip = Eigen::Matrix4d::Identity();
  flip(1, 1) = -1;
  flip(2, 2) = -1;
  return (flip * model.projector_from_tracker.matrix()).cast<float>();
}

ProjectorView::ProjectorView(const projector::ProjectorModel& model) : model_(model) {
  if (model.width <= 0 || model.height <= 0 || model.width > 16384 || model.height > 16384) {
    throw InvalidInput("projector view: size " + std::to_string(model.width) + "×" + std::to_string(model.height) +
                       " is not from 1 to 16384");
  }
  const std::size_t count = static_cast<std::size_t>(model.width) * static_cast<std::size_t>(model.height);
  std::vector<Eigen::Vector2d> undistorted(count);
  Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), high = -low;
  for (int v = 0; v < model.height; ++v) {
    for (int u = 0; u < model.width; ++u) {
      const Eigen::Vector2d distorted((u - model.cx) / model.fx, (v - model.cy) / model.fy);
      const std::optional<Eigen::Vector2d> n = model.undistort(distorted);
      if (!n) throw InvalidInput("projector view: the distortion cannot be inverted at pixel (" + std::to_string(u) + ", " + std::to_string(v) + ")");
      const Eigen::Vector2d pixel(model.fx * n->x() + model.cx, model.fy * n->y() + model.cy);
      undistorted[static_cast<std::size_t>(v) * model.width + u] = pixel;
      low = low.cwiseMin(pixel);
      high = high.cwiseMax(pixel);
    }
  }
  // The undistorted render covers the projector's image and every position the remap reads, plus a pixel
  // for the bilinear neighbours; at most three times the image across.
  low = low.cwiseMin(Eigen::Vector2d(0, 0)) - Eigen::Vector2d::Constant(1);
  high = high.cwiseMax(Eigen::Vector2d(model.width - 1, model.height - 1)) + Eigen::Vector2d::Constant(1);
  if (high.x() - low.x() > 3.0 * model.width || high.y() - low.y() > 3.0 * model.height) {
    throw InvalidInput("projector view: the distortion reaches more than three times the image across");
  }
  const Eigen::Vector2d offset = -low.array().floor().matrix();
  width_ = static_cast<int>(std::ceil(high.x() + offset.x())) + 1;
  height_ = static_cast<int>(std::ceil(high.y() + offset.y())) + 1;
  cx_ = model.cx + offset.x();
  cy_ = model.cy + offset.y();
  source_.resize(count);
  for (std::size_t i = 0; i < count; ++i) source_[i] = (undistorted[i] + offset).cast<float>();
}

FrameDesc ProjectorView::undistorted_frame(const Mesh& mesh, const Similarity& mesh_from_tracker) const {
  return undistorted_frame(bounds(mesh), mesh_from_tracker);
}

FrameDesc ProjectorView::undistorted_frame(const Aabb& box, const Similarity& mesh_from_tracker) const {
  const Similarity tracker_from_mesh = mesh_from_tracker.inverse();
  FrameDesc frame;
  frame.width = width_;
  frame.height = height_;
  frame.model = tracker_from_mesh.matrix().cast<float>();
  frame.view = projector_eye_from_tracker(model_);
  double nearest = std::numeric_limits<double>::infinity(), farthest = 0;
  const Eigen::Isometry3d projector_from_mesh =
      model_.projector_from_tracker * Eigen::Isometry3d(tracker_from_mesh.matrix());
  for (int corner = 0; corner < 8 && !box.empty(); ++corner) {
    const Eigen::Vector3d p((corner & 1 ? box.max : box.min).x(), (corner & 2 ? box.max : box.min).y(),
                            (corner & 4 ? box.max : box.min).z());
    const double z = (projector_from_mesh * p).z();
    nearest = std::min(nearest, z);
    farthest = std::max(farthest, z);
  }
  const double far_plane = farthest > 0 ? 1.01 * farthest : 1.0;
  const double near_plane = std::max(nearest * 0.99, far_plane * 1e-4);
  frame.projection = projector_projection(model_.fx, model_.fy, cx_, cy_, width_, height_, static_cast<float>(near_plane),
                                          static_cast<float>(far_plane));
  frame.background = {0, 0, 0, 255};
  frame.ambient = 1.0f;  // unlit: the projector shows the colours themselves
  return frame;
}

RgbaImage ProjectorView::distort(const RgbaImage& undistorted) const {
  if (undistorted.width != width_ || undistorted.height != height_) {
    throw InvalidInput("projector view: the undistorted image is " + std::to_string(undistorted.width) + "×" +
                       std::to_string(undistorted.height) + ", expected " + std::to_string(width_) + "×" +
                       std::to_string(height_));
  }
  RgbaImage out(model_.width, model_.height, Rgba8{0, 0, 0, 255});
  for (int v = 0; v < model_.height; ++v) {
    for (int u = 0; u < model_.width; ++u) {
      const Eigen::Vector2f s = source_[static_cast<std::size_t>(v) * model_.width + u];
      const int x0 = static_cast<int>(std::floor(s.x())), y0 = static_cast<int>(std::floor(s.y()));
      const float ax = s.x() - static_cast<float>(x0), ay = s.y() - static_cast<float>(y0);
      const Rgba8 c00 = undistorted.at(x0, y0), c10 = undistorted.at(x0 + 1, y0);
      const Rgba8 c01 = undistorted.at(x0, y0 + 1), c11 = undistorted.at(x0 + 1, y0 + 1);
      const auto mix = [&](std::uint8_t a, std::uint8_t b, std::uint8_t c, std::uint8_t d) {
        const float top = a + ax * (b - a), bottom = c + ax * (d - c);
        return static_cast<std::uint8_t>(std::lround(top + ay * (bottom - top)));
      };
      out.at(u, v) = {mix(c00.r, c10.r, c01.r, c11.r), mix(c00.g, c10.g, c01.g, c11.g), mix(c00.b, c10.b, c01.b, c11.b), 255};
    }
  }
  return out;
}

RgbaImage ProjectorView::render(Renderer& renderer, const Mesh& mesh, const Similarity& mesh_from_tracker) const {
  Mesh unlit = mesh;
  unlit.materials.assign(unlit.positions.size(), Material{0, 1});
  renderer.upload_mesh(unlit);
  renderer.draw(undistorted_frame(mesh, mesh_from_tracker), {});
  return distort(renderer.read_pixels());
}

}  // namespace scanpaint::render
