#pragma once
// What the brush panel edits: a paint::Brush plus the parameters of every colour source, kept while another
// source is chosen (so that switching from an image texture to a solid colour and back keeps the image and
// its plane). build_brush() turns it into the brush the canvas paints with; the panel, the plane tool and the
// tests all go through it.

#include <filesystem>
#include <memory>
#include <vector>

#include "io/image_file.h"
#include "io/volume_file.h"
#include "paint/brush.h"
#include "paint/image_texture.h"
#include "paint/solid_texture.h"

namespace scanpaint::app {

enum class SourceKind { solid_color, solid_texture, volume_texture, image_texture };
const char* to_string(SourceKind kind);

struct BrushSettings {
  //! Shape, fill, occlusion, filter, channels, glue, displacement and refine are taken from here as they
  //! are; its source is replaced by the one chosen below.
  paint::Brush brush;
  SourceKind source = SourceKind::solid_color;
  Rgba8 color{255, 0, 0, 255};
  paint::SolidTextureOptions solid;
  //! The loaded volume and image (null until a file is loaded); their options hold the file path.
  std::shared_ptr<const io::RgbaVolume> volume;
  paint::VolumeTextureOptions volume_options;
  std::shared_ptr<const io::ImageRgba8> image;
  paint::ImageTextureOptions image_options;
  //! The displacement brush's parameters, used when brush.displace is set (kept while it is off).
  paint::Displacement displace{0.001f, 1, 0.004f};
  //! The pressure response, used when brush.pressure is set (kept while it is off). The default: a light
  //! touch paints a third of the size at a fifth of the alpha, full force the brush as set.
  paint::Pressure pressure{paint::PressureRange{1.0f / 3.0f, 1.0f}, paint::PressureRange{0.2f, 1.0f}, 1.0f};
};

//! The settings that show `brush`: its source kind and parameters. Parameters of the kinds the brush does not
//! use, and the displacement parameters when it has none, are kept from `previous`.
BrushSettings settings_from_brush(const paint::Brush& brush, const BrushSettings& previous = {});

//! The brush the settings describe. Throws InvalidInput naming the setting when a texture's file has not
//! been loaded, a texture parameter is out of range, or the brush is invalid (paint::validate_brush).
paint::Brush build_brush(const BrushSettings& settings);

//! The plane rotation whose normal (z) is `normal` and whose image up (y) is `up` made perpendicular to it
//! (the view's up, then +y, then +x when up is parallel to the normal), as BRUSH.json's "normal" and "up".
//! Throws InvalidInput for a zero or non-finite normal.
Eigen::Quaternionf plane_rotation(const Vec3f& normal, const Vec3f& up);

//! Turns the displacement brush on (with settings.displace) or off in settings.brush.
void set_displacement(BrushSettings& settings, bool on);
//! Turns the pressure response on (with settings.pressure) or off in settings.brush.
void set_pressure(BrushSettings& settings, bool on);

//! The pressure response drawn as curves: for n forces evenly from 0 to 1, the size factor and the alpha the
//! brush paints with (1 and the filter's alpha where the response leaves them alone). n >= 2.
struct PressureCurve {
  std::vector<float> force, radius_factor, alpha;
};
PressureCurve pressure_curve(const paint::Brush& brush, int n);

//! Reads a SCANPAINT_VOLUME file into settings.volume (and its path into volume_options) and selects the
//! volume texture. Throws IoError naming the file; the settings are unchanged then.
void load_volume(BrushSettings& settings, const std::filesystem::path& path);
//! Reads a PNG or JPEG into settings.image (and its path into image_options) and selects the image texture;
//! the plane keeps its place and width, and its height follows the image's aspect ratio. Throws IoError
//! naming the file; the settings are unchanged then.
void load_image(BrushSettings& settings, const std::filesystem::path& path);

}  // namespace scanpaint::app
