#include "app/brush_controller.h"

#include "core/errors.h"

namespace scanpaint::app {

BrushController::BrushController(Document& document, MessageLog& messages)
    : document_(document), messages_(messages) {
  document_.add_observer(this);
}

BrushController::~BrushController() { document_.remove_observer(this); }

void BrushController::document_opened(Document& document) { brush_changed(document.brush()); }

void BrushController::brush_changed(const paint::Brush& brush) {
  settings_ = settings_from_brush(brush, settings_);
  settings_error_.clear();
  plane_dragged_ = false;
}

bool BrushController::set_brush(const paint::Brush& brush) {
  try {
    try {
      document_.set_brush(brush);
    } catch (const IoError&) {
      brush_changed(brush);  // the canvas took it; only the journal record failed (reported below)
      throw;
    }
    brush_changed(brush);
    return true;
  } catch (const std::exception& e) {
    messages_.error(std::string("brush: ") + e.what());
    return false;
  }
}

bool BrushController::set_brush_settings(const BrushSettings& wanted) {
  const BrushSettings settings = wanted;  // `wanted` may be settings_ itself, which set_brush replaces
  paint::Brush brush;
  try {
    brush = build_brush(settings);
  } catch (const std::exception& e) {
    settings_ = settings;
    // Reported once per distinct reason, not on every frame a slider is held out of range.
    if (settings_error_ != e.what()) messages_.error(std::string("brush: ") + e.what());
    settings_error_ = e.what();
    return false;
  }
  if (!set_brush(brush)) return false;
  settings_ = settings;  // keeps the parameters of the sources not in use
  return true;
}

bool BrushController::load_texture(SourceKind kind, const std::filesystem::path& path) {
  BrushSettings s = settings_;
  try {
    switch (kind) {
      case SourceKind::volume_texture:
        load_volume(s, path);
        break;
      case SourceKind::image_texture:
        load_image(s, path);
        break;
      case SourceKind::solid_color:
      case SourceKind::solid_texture:
        throw InvalidInput(std::string("a ") + to_string(kind) + " has no file");
    }
  } catch (const std::exception& e) {
    messages_.error(std::string("load texture: ") + e.what());
    return false;
  }
  if (!set_brush_settings(s)) return false;
  messages_.info("texture " + path.string() + " loaded");
  return true;
}

std::optional<Rgba8> BrushController::brush_color() const {
  if (const auto* solid = dynamic_cast<const paint::SolidColor*>(brush().source.get())) return solid->color();
  return std::nullopt;
}

bool BrushController::set_brush_color(Rgba8 color) {
  paint::Brush b = brush();
  b.source = std::make_shared<paint::SolidColor>(color);
  return set_brush(b);
}

bool BrushController::scale_brush(float factor) {
  paint::Brush b = brush();
  b.shape.radius *= factor;
  b.shape.length *= factor;
  b.shape.height *= factor;
  return set_brush(b);
}

std::optional<paint::TexturePlane> BrushController::image_plane() const {
  if (settings_.source != SourceKind::image_texture || !settings_.image) return std::nullopt;
  return settings_.image_options.plane;
}

bool BrushController::place_plane(const Vec3f& origin, const Eigen::Quaternionf& rotation) {
  if (!image_plane()) return false;
  BrushSettings s = settings_;
  s.image_options.plane.origin = origin;
  s.image_options.plane.rotation = rotation;
  return set_brush_settings(s);
}

bool BrushController::scale_plane(float factor) {
  if (!image_plane()) return false;
  BrushSettings s = settings_;
  s.image_options.plane.width *= factor;
  s.image_options.plane.height *= factor;
  return set_brush_settings(s);
}

void BrushController::preview_plane(const paint::TexturePlane& plane) {
  if (!image_plane()) return;
  settings_.image_options.plane = plane;
  plane_dragged_ = true;
}

void BrushController::commit_plane() {
  if (!plane_dragged_) return;
  set_brush_settings(settings_);
  plane_dragged_ = false;
}

}  // namespace scanpaint::app
