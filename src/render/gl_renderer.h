#pragma once
// The OpenGL 3.3 core backend (through libepoxy). Gouraud shading as in the paper (§3): lighting is
// evaluated per vertex, with per-vertex Blinn-Phong coefficients (specular strength = specular / 255,
// exponent = max(1, shininess)), and interpolated across triangles. The light is a directional headlight.
//
// Each attribute has its own buffer, so painting colour sends four bytes per touched vertex and nothing
// else. A textured mesh (renderer.h) is laid out with one GPU vertex per distinct (position, UV) pair
// (render/gpu_layout.h; a partial upload reaches every copy) and drawn one texture at a time; the texture
// is sampled per pixel (bilinear, wrapping, no mipmaps) and multiplied by the interpolated vertex colour and
// light, plus the interpolated specular term. Needs a current GL 3.3 core context (a GLFW window or HeadlessContext) for its whole life.

#include <memory>

#include "render/lazy_redraw.h"
#include "render/renderer.h"

namespace scanpaint::render {

struct GlRendererOptions {
  //! Draw into an own framebuffer object sized to each frame (headless); otherwise into framebuffer 0.
  bool offscreen = false;
  //! Keep each frame's mesh colour, depth and winning face offscreen and, while nothing but vertex colours
  //! and materials changed, redraw only the faces touched since (render/lazy_redraw.h). Pixel-identical to
  //! a full redraw; costs a colour and depth copy per frame and 12 bytes per pixel.
  bool lazy_redraw = true;
};

class GlRenderer final : public Renderer {
 public:
  //! Compiles the shaders and creates the buffers in the current context. Throws GlError.
  explicit GlRenderer(GlRendererOptions options = {});
  ~GlRenderer() override;
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  //! Throws InvalidInput for an invalid mesh or a texture larger than GL_MAX_TEXTURE_SIZE (before sending
  //! anything), GlError if GL runs out of memory.
  void upload_mesh(const Mesh& mesh) override;
  void upload_ranges(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) override;
  //! glTexSubImage2D per rectangle, straight from the texture's rows (GL_UNPACK_ROW_LENGTH, SKIP_PIXELS,
  //! SKIP_ROWS); the next frame is drawn in full.
  void upload_texels(const Mesh& mesh, std::uint32_t texture, std::span<const TexelRect> rects) override;
  //! Throws InvalidInput for a non-positive size, GlError on a GL error.
  void draw(const FrameDesc& frame, const Overlay& overlay) override;
  //! Reads the framebuffer drawn last (the back buffer of a window before it is swapped).
  RgbaImage read_pixels() override;
  const UploadCounters& counters() const override;
  std::string description() const override;
  //! Why the last frame was drawn in full (FullReason::none when it was lazy).
  FullReason last_full_reason() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scanpaint::render
