#pragma once
// Where paint comes from: one interface that gives the paint for a vertex at a position. The solid colour is
// here; textures (paper §4.3) are further sources behind the same interface: solid textures indexed by
// position (solid_texture.h) and 2D images projected from a plane (image_texture.h).

#include <cstdint>

#include "core/mesh.h"

namespace scanpaint::paint {

class ColorSource {
 public:
  virtual ~ColorSource() = default;
  //! The paint for `vertex` at `position` (mesh coordinates). Its alpha is the paint's opacity, which scales
  //! the filter's alpha. Called concurrently from several threads: implementations must be thread-safe.
  virtual Rgba8 color_at(std::uint32_t vertex, const Vec3f& position) const = 0;
  //! The length of the smallest feature this source can show, mesh units; 0 = no detail (a solid colour).
  //! A mesh whose edges are longer than this cannot show all of the source (refinement under the brush).
  virtual float detail_length() const { return 0; }
};

//! What a texture shows outside its image or volume. clamp: nothing (alpha 0, so no paint is laid there);
//! tile: the image or volume repeats.
enum class TextureWrap { clamp, tile };

class SolidColor final : public ColorSource {
 public:
  explicit SolidColor(Rgba8 color) : color_(color) {}
  Rgba8 color_at(std::uint32_t, const Vec3f&) const override { return color_; }
  Rgba8 color() const { return color_; }

 private:
  Rgba8 color_;
};

//! Which per-vertex values the paint goes into. The colour channel takes the paint's RGB (and composites its
//! alpha); the lighting coefficients take the paint's luminance, so grey paint of value g sets specular or
//! shininess towards g.
struct Channels {
  bool color = true;
  bool specular = false;
  bool shininess = false;
  bool any() const { return color || specular || shininess; }
  bool materials() const { return specular || shininess; }
  friend bool operator==(const Channels&, const Channels&) = default;
};

}  // namespace scanpaint::paint
