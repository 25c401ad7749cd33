#pragma once
// 2D image textures projected orthographically from a plane (paper §4.3): each vertex takes the image colour
// and alpha at its projection onto the plane, sampled bilinearly (premultiplied alpha). The projection goes
// straight through the mesh: vertices on either side of the plane, and on its back, get the same paint (the
// brush's occlusion test decides which of them are painted).

#include <Eigen/Geometry>
#include <filesystem>
#include <memory>

#include "core/mesh.h"
#include "io/image_file.h"
#include "paint/color_source.h"

namespace scanpaint::paint {

//! Where the image lies in mesh space. In the plane's own frame the image spans x in [-width/2, width/2]
//! (left to right) and y in [-height/2, height/2] (bottom to top), centred on the origin; `rotation` turns
//! that frame into mesh coordinates, so the image's right is rotation·x, its up rotation·y and the plane
//! normal rotation·z. The identity puts the image in the mesh's xy-plane, upright, facing +z.
struct TexturePlane {
  //! The image centre, mesh coordinates.
  Vec3f origin = Vec3f::Zero();
  //! Need not be unit (it is normalized when used) but must be non-zero and finite; (w, x, y, z).
  Eigen::Quaternionf rotation = Eigen::Quaternionf::Identity();
  //! The image's size on the plane, mesh units (> 0).
  float width = 1.0f;
  float height = 1.0f;
};

struct ImageTextureOptions {
  TexturePlane plane;
  //! clamp: outside the image nothing is painted (alpha 0); tile: the image repeats over the whole plane.
  TextureWrap wrap = TextureWrap::clamp;
  //! The file it was read from, kept for BRUSH.json; may be empty.
  std::filesystem::path path;
};

class ImageTexture final : public ColorSource {
 public:
  //! Throws InvalidInput for a missing or empty image or an unusable plane (see TexturePlane).
  ImageTexture(std::shared_ptr<const io::ImageRgba8> image, const ImageTextureOptions& options);
  Rgba8 color_at(std::uint32_t vertex, const Vec3f& position) const override;
  //! The smaller of the pixel's width and height on the plane.
  float detail_length() const override;
  //! Image coordinates of a position's projection: u from 0 (left edge) to 1 (right), v from 0 (top edge)
  //! to 1 (bottom); pixel (x, y) covers [x, x + 1] / width × [y, y + 1] / height.
  Eigen::Vector2f project(const Vec3f& position) const;
  const ImageTextureOptions& options() const { return options_; }
  const io::ImageRgba8& image() const { return *image_; }

 private:
  std::shared_ptr<const io::ImageRgba8> image_;
  ImageTextureOptions options_;
  Vec3f u_axis_;  // image right / width
  Vec3f v_axis_;  // image up / height
};

}  // namespace scanpaint::paint
