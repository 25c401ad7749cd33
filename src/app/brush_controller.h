#pragma once
// The brush panel's logic: what it edits (BrushSettings: the brush and the parameters of every colour
// source), the brush they build, its colour and size, the texture files and the image texture's plane.
// The brush itself is the document's (journaled in its project); this keeps the settings in step with it.

#include <filesystem>
#include <optional>
#include <string>

#include "app/brush_settings.h"
#include "app/document.h"
#include "app/message_log.h"
#include "paint/brush.h"
#include "paint/image_texture.h"

namespace scanpaint::app {

class BrushController final : private DocumentObserver {
 public:
  //! Both must outlive the controller.
  BrushController(Document& document, MessageLog& messages);
  ~BrushController() override;
  BrushController(const BrushController&) = delete;
  BrushController& operator=(const BrushController&) = delete;

  const paint::Brush& brush() const { return document_.brush(); }
  //! Makes `brush` the document's; the settings follow it. False, with a message, when it is refused.
  bool set_brush(const paint::Brush& brush);
  //! What the brush panel edits.
  const BrushSettings& brush_settings() const { return settings_; }
  //! Keeps the settings (so the panel shows them) and, when build_brush accepts them, makes their brush the
  //! document's. Otherwise the brush stays as it was, brush_settings_error() says why and a message reports it.
  bool set_brush_settings(const BrushSettings& settings);
  //! Why the settings give no brush (empty when they do).
  const std::string& brush_settings_error() const { return settings_error_; }
  //! Loads a volume (SourceKind::volume_texture) or image (image_texture) file into the settings and selects
  //! it; a file that cannot be read is reported and changes nothing.
  bool load_texture(SourceKind kind, const std::filesystem::path& path);

  //! The brush's solid colour (its source), or nullopt when the source is a texture.
  std::optional<Rgba8> brush_color() const;
  bool set_brush_color(Rgba8 color);
  //! Multiplies every size of the brush ([ and ] step by 1.25).
  bool scale_brush(float factor);

  // The image texture's plane.
  //! The image plane drawn in the view, when the settings hold an image texture.
  std::optional<paint::TexturePlane> image_plane() const;
  //! Puts the plane at `origin` with `rotation` (its x, y image axes and normal); false without an image.
  bool place_plane(const Vec3f& origin, const Eigen::Quaternionf& rotation);
  //! Multiplies the image plane's width and height (the wheel with the plane tool: 1.1 per step).
  bool scale_plane(float factor);
  //! While the plane is dragged, only the settings follow it (drawn, not painted with) ...
  void preview_plane(const paint::TexturePlane& plane);
  //! ... until the drag ends: the brush takes the plane where it was left. Nothing when no drag is pending.
  void commit_plane();
  bool plane_pending() const { return plane_dragged_; }

 private:
  void document_opened(Document&) override;
  //! The settings after a brush change that did not come from the settings.
  void brush_changed(const paint::Brush& brush);

  Document& document_;
  MessageLog& messages_;
  BrushSettings settings_;
  std::string settings_error_;
  bool plane_dragged_ = false;
};

}  // namespace scanpaint::app
