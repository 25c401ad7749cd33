#include "app/brush_settings.h"

#include <algorithm>
#include <string>

#include "core/errors.h"

namespace scanpaint::app {

const char* to_string(SourceKind kind) {
  switch (kind) {
    case SourceKind::solid_color:
      return "solid colour";
    case SourceKind::solid_texture:
      return "solid texture";
    case SourceKind::volume_texture:
      return "volume texture";
    case SourceKind::image_texture:
      return "image texture";
  }
  return "?";
}

BrushSettings settings_from_brush(const paint::Brush& brush, const BrushSettings& previous) {
  BrushSettings s = previous;
  s.brush = brush;
  if (brush.displace) s.displace = *brush.displace;
  if (brush.pressure) s.pressure = *brush.pressure;
  const paint::ColorSource* source = brush.source.get();
  if (const auto* solid = dynamic_cast<const paint::SolidColor*>(source)) {
    s.source = SourceKind::solid_color;
    s.color = solid->color();
  } else if (const auto* texture = dynamic_cast<const paint::SolidTexture*>(source)) {
    s.source = SourceKind::solid_texture;
    s.solid = texture->options();
  } else if (const auto* volume = dynamic_cast<const paint::VolumeTexture*>(source)) {
    s.source = SourceKind::volume_texture;
    s.volume_options = volume->options();
    // Shared with the brush, which holds it for as long as these settings may.
    s.volume = std::shared_ptr<const io::RgbaVolume>(brush.source, &volume->volume());
  } else if (const auto* image = dynamic_cast<const paint::ImageTexture*>(source)) {
    s.source = SourceKind::image_texture;
    s.image_options = image->options();
    s.image = std::shared_ptr<const io::ImageRgba8>(brush.source, &image->image());
  }
  return s;
}

paint::Brush build_brush(const BrushSettings& settings) {
  paint::Brush brush = settings.brush;
  switch (settings.source) {
    case SourceKind::solid_color:
      brush.source = std::make_shared<paint::SolidColor>(settings.color);
      break;
    case SourceKind::solid_texture:
      try {
        brush.source = std::make_shared<paint::SolidTexture>(settings.solid);
      } catch (const InvalidInput& e) {
        throw InvalidInput(std::string("solid texture: ") + e.what());
      }
      break;
    case SourceKind::volume_texture:
      if (!settings.volume) throw InvalidInput("volume texture: no volume file is loaded");
      try {
        brush.source = std::make_shared<paint::VolumeTexture>(settings.volume, settings.volume_options);
      } catch (const InvalidInput& e) {
        throw InvalidInput("volume texture " + settings.volume_options.path.string() + ": " + e.what());
      }
      break;
    case SourceKind::image_texture:
      if (!settings.image) throw InvalidInput("image texture: no image file is loaded");
      try {
        brush.source = std::make_shared<paint::ImageTexture>(settings.image, settings.image_options);
      } catch (const InvalidInput& e) {
        throw InvalidInput("image texture " + settings.image_options.path.string() + ": " + e.what());
      }
      break;
  }
  paint::validate_brush(brush);
  return brush;
}

Eigen::Quaternionf plane_rotation(const Vec3f& normal, const Vec3f& up) {
  if (!normal.allFinite() || !(normal.norm() > 0))
    throw InvalidInput("image plane: the normal must be a non-zero finite vector");
  const Vec3f z = normal.normalized();
  Vec3f y = Vec3f::Zero();
  for (const Vec3f& candidate : {up, Vec3f(Vec3f::UnitY()), Vec3f(Vec3f::UnitX())}) {
    if (!candidate.allFinite()) continue;
    y = candidate - candidate.dot(z) * z;
    if (y.norm() > 1e-4f * std::max(candidate.norm(), 1e-30f)) break;
  }
  y.normalize();
  Eigen::Matrix3f frame;
  frame.col(0) = y.cross(z);
  frame.col(1) = y;
  frame.col(2) = z;
  return Eigen::Quaternionf(frame).normalized();
}

void set_displacement(BrushSettings& settings, bool on) {
  if (on) {
    settings.brush.displace = settings.displace;
  } else {
    settings.brush.displace.reset();
  }
}

void set_pressure(BrushSettings& settings, bool on) {
  if (on) {
    settings.brush.pressure = settings.pressure;
  } else {
    settings.brush.pressure.reset();
  }
}

PressureCurve pressure_curve(const paint::Brush& brush, int n) {
  if (n < 2) throw InvalidInput("a pressure curve needs at least two points");
  PressureCurve curve;
  for (int i = 0; i < n; ++i) {
    const float force = static_cast<float>(i) / static_cast<float>(n - 1);
    float radius = 1.0f, alpha = brush.filter.alpha;
    if (brush.pressure) {
      const float response = brush.pressure->response(force);
      if (brush.pressure->radius) radius = brush.pressure->radius->at(response);
      if (brush.pressure->alpha) alpha = brush.pressure->alpha->at(response);
    }
    curve.force.push_back(force);
    curve.radius_factor.push_back(radius);
    curve.alpha.push_back(alpha);
  }
  return curve;
}

void load_volume(BrushSettings& settings, const std::filesystem::path& path) {
  std::error_code error;
  std::filesystem::path absolute = std::filesystem::absolute(path, error);
  if (error) absolute = path;
  auto volume = std::make_shared<const io::RgbaVolume>(io::read_volume_file(absolute));
  settings.volume = std::move(volume);
  settings.volume_options.path = absolute;
  settings.source = SourceKind::volume_texture;
}

void load_image(BrushSettings& settings, const std::filesystem::path& path) {
  std::error_code error;
  std::filesystem::path absolute = std::filesystem::absolute(path, error);
  if (error) absolute = path;
  auto image = std::make_shared<const io::ImageRgba8>(io::read_image_file(absolute));
  paint::TexturePlane& plane = settings.image_options.plane;
  if (image->width > 0)
    plane.height = plane.width * static_cast<float>(image->height) / static_cast<float>(image->width);
  settings.image = std::move(image);
  settings.image_options.path = absolute;
  settings.source = SourceKind::image_texture;
}

}  // namespace scanpaint::app
