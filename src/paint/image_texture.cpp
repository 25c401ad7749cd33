#include "paint/image_texture.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/errors.h"
#include "paint/texture_sampling.h"

namespace scanpaint::paint {

ImageTexture::ImageTexture(std::shared_ptr<const io::ImageRgba8> image, const ImageTextureOptions& options)
    : image_(std::move(image)), options_(options) {
  if (!image_ || image_->width < 1 || image_->height < 1 ||
      image_->pixels.size() != static_cast<std::size_t>(image_->width) * static_cast<std::size_t>(image_->height))
    throw InvalidInput("image texture: no image, or its size disagrees with its pixels");
  const TexturePlane& plane = options_.plane;
  if (!plane.origin.allFinite()) throw InvalidInput("image texture: plane origin must be finite");
  const float norm = plane.rotation.norm();
  if (!(norm > 1e-6f && std::isfinite(norm)))
    throw InvalidInput("image texture: plane rotation must be a non-zero finite quaternion");
  for (const float size : {plane.width, plane.height})
    if (!(size > 0.0f) || !std::isfinite(size))
      throw InvalidInput("image texture: plane width and height must be positive and finite, got " +
                         std::to_string(size));
  const Eigen::Matrix3f r = plane.rotation.normalized().toRotationMatrix();
  u_axis_ = r.col(0) / plane.width;
  v_axis_ = r.col(1) / plane.height;
}

Eigen::Vector2f ImageTexture::project(const Vec3f& position) const {
  const Vec3f d = position - options_.plane.origin;
  return {0.5f + d.dot(u_axis_), 0.5f - d.dot(v_axis_)};
}

float ImageTexture::detail_length() const {
  return std::min(options_.plane.width / static_cast<float>(image_->width),
                  options_.plane.height / static_cast<float>(image_->height));
}

Rgba8 ImageTexture::color_at(std::uint32_t, const Vec3f& position) const {
  const io::ImageRgba8& image = *image_;
  const Eigen::Vector2f uv = project(position);
  const bool clamp = options_.wrap == TextureWrap::clamp;
  if (clamp && !(uv.x() >= 0.0f && uv.x() <= 1.0f && uv.y() >= 0.0f && uv.y() <= 1.0f)) return {0, 0, 0, 0};
  const int size[2] = {image.width, image.height};
  int lo[2], hi[2];
  float f[2];
  for (int k = 0; k < 2; ++k) {
    const std::int64_t n = size[k];
    // Pixel centres sit at (i + 0.5) / n.
    float x = uv[k] * static_cast<float>(n) - 0.5f;
    if (clamp) {
      x = std::clamp(x, 0.0f, static_cast<float>(n - 1));
      const std::int64_t i = detail::split_coordinate(x, f[k]);
      lo[k] = static_cast<int>(i);
      hi[k] = static_cast<int>(std::min(i + 1, n - 1));
    } else {
      std::int64_t i = detail::split_coordinate(x, f[k]) % n;
      if (i < 0) i += n;
      lo[k] = static_cast<int>(i);
      hi[k] = static_cast<int>((i + 1) % n);
    }
  }
  const Rgba8 texels[4] = {image.at(lo[0], lo[1]), image.at(hi[0], lo[1]), image.at(lo[0], hi[1]),
                           image.at(hi[0], hi[1])};
  const float weights[4] = {(1 - f[0]) * (1 - f[1]), f[0] * (1 - f[1]), (1 - f[0]) * f[1], f[0] * f[1]};
  return detail::mix_texels(texels, weights);
}

}  // namespace scanpaint::paint
