#pragma once
// The mock backend: no GL, records every call, counts bytes exactly as GlRenderer does. Application logic and
// the lazy-redraw bookkeeping are tested against it. It decides full and lazy frames (render/lazy_redraw.h)
// and counts their triangles as GlRenderer does, but draws no pixels.

#include <utility>
#include <vector>

#include "render/gpu_layout.h"
#include "render/lazy_redraw.h"
#include "render/renderer.h"

namespace scanpaint::render {

class NullRenderer final : public Renderer {
 public:
  struct RangeUpload {
    std::vector<VertexRange> ranges;
    std::uint32_t attributes = 0;
  };
  struct TexelUpload {
    std::uint32_t texture = 0;
    std::vector<TexelRect> rects;
  };

  void upload_mesh(const Mesh& mesh) override;
  void upload_ranges(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) override;
  void upload_texels(const Mesh& mesh, std::uint32_t texture, std::span<const TexelRect> rects) override;
  void draw(const FrameDesc& frame, const Overlay& overlay) override;
  //! An image of the last frame's size filled with its background colour.
  RgbaImage read_pixels() override;
  const UploadCounters& counters() const override { return counters_; }
  std::string description() const override { return "null renderer"; }

  std::size_t uploaded_vertex_count() const { return vertex_count_; }
  std::size_t uploaded_face_count() const { return face_count_; }
  const std::vector<RangeUpload>& range_uploads() const { return range_uploads_; }
  const std::vector<TexelUpload>& texel_uploads() const { return texel_uploads_; }
  //! The GPU layout GlRenderer would use for the uploaded mesh (split seam vertices, texture groups).
  const GpuMeshLayout& layout() const { return layout_; }
  const std::vector<FrameDesc>& frames() const { return frames_; }
  const Overlay& last_overlay() const { return last_overlay_; }
  //! Why the last frame was full (FullReason::none when it was lazy), decided as GlRenderer decides.
  FullReason last_full_reason() const { return last_reason_; }
  void clear_log() {
    range_uploads_.clear();
    texel_uploads_.clear();
    frames_.clear();
  }

 private:
  UploadCounters counters_;
  std::size_t vertex_count_ = 0;
  std::size_t face_count_ = 0;
  bool uploaded_ = false;
  std::vector<RangeUpload> range_uploads_;
  std::vector<TexelUpload> texel_uploads_;
  GpuMeshLayout layout_;
  std::vector<std::pair<int, int>> texture_sizes_;
  std::vector<FrameDesc> frames_;
  Overlay last_overlay_;
  LazyRedraw lazy_;
  FullReason last_reason_ = FullReason::no_kept_frame;
};

//! Throws InvalidInput unless every range lies within [0, vertex_count) and the mesh still has that count.
void check_ranges(const Mesh& mesh, std::size_t uploaded_vertex_count, std::span<const VertexRange> ranges);
//! Bytes a full upload of this mesh sends: every attribute of every GPU vertex plus the indices; for a
//! textured mesh the GPU vertices are those of its layout (seam copies included) and carry a UV each.
//! Textures are not included (full_texture_bytes).
std::uint64_t full_upload_bytes(const Mesh& mesh);
std::uint64_t full_upload_bytes(const Mesh& mesh, const GpuMeshLayout& layout);
//! Bytes of the textures a full upload of this textured mesh sends (0 for a mesh drawn untextured).
std::uint64_t full_texture_bytes(const Mesh& mesh);
//! Throws InvalidInput unless the GPU holds texture `texture` at the mesh's size of it (`uploaded_sizes`:
//! width and height per texture uploaded) and every rectangle lies inside it with no negative size.
void check_texel_rects(const Mesh& mesh, std::uint32_t texture, std::span<const std::pair<int, int>> uploaded_sizes,
                       std::span<const TexelRect> rects);

}  // namespace scanpaint::render
