#pragma once
// The paper's lazy redraw (§4.2) in modern form. Painting reports the vertices each sample changed;
// MeshSync collects them across all samples of a frame and, once per frame, coalesces them into sorted
// vertex ranges and uploads only those. The whole mesh is sent only on load and after a topology change.
// Texel paint likewise: the rectangles marked during a frame go out with its flush, one upload_texels()
// call per texture.

#include <cstdint>
#include <span>
#include <vector>

#include "core/mesh.h"
#include "render/renderer.h"

namespace scanpaint::render {

//! Sorts and deduplicates `vertices`, then merges them into ranges; two runs closer than `max_gap`
//! untouched vertices become one range (one buffer update beats several tiny ones). max_gap = 0 merges only
//! adjacent vertices, so the ranges cover exactly the given vertices. Modifies `vertices` (sorted, unique).
std::vector<VertexRange> coalesce_ranges(std::vector<std::uint32_t>& vertices, std::uint32_t max_gap);

struct FrameUpload {
  bool full = false;                 //!< the whole mesh was sent
  std::size_t vertices_touched = 0;  //!< distinct vertices marked since the last flush
  std::size_t ranges = 0;
  std::uint64_t bytes = 0;           //!< mesh bytes sent by this flush
  std::size_t texel_rects = 0;       //!< texel rectangles sent (0 when the whole mesh went)
  std::uint64_t texture_bytes = 0;   //!< texture bytes sent, the whole textures of a full upload included
};

class MeshSync {
 public:
  //! max_gap: see coalesce_ranges.
  explicit MeshSync(std::uint32_t max_gap = 8) : max_gap_(max_gap) {}

  //! Records that these vertices changed in the named attributes (attribute:: bits). Cheap: it appends.
  void mark_vertices(std::span<const std::uint32_t> vertices, std::uint32_t attributes);
  //! Records that these texels of mesh.textures[texture] changed (texel::TexelCanvas::take_dirty_rects, per
  //! texture). Cheap: it appends.
  void mark_texels(std::uint32_t texture, std::span<const TexelRect> rects);
  //! The next flush sends the whole mesh (load, topology change, a new renderer).
  void mark_all() { full_pending_ = true; }
  bool pending() const { return full_pending_ || !dirty_.empty() || texels_pending_; }

  //! Sends what changed since the last flush and forgets it. Vertex indices beyond the mesh are ignored
  //! (they can only come from a mesh that has since been replaced, and then a full upload is pending).
  FrameUpload flush(Renderer& renderer, const Mesh& mesh);

 private:
  std::uint32_t max_gap_;
  bool full_pending_ = true;
  std::vector<std::uint32_t> dirty_;
  std::uint32_t dirty_attributes_ = 0;
  //! Per texture, the rectangles marked since the last flush.
  std::vector<std::vector<TexelRect>> dirty_texels_;
  bool texels_pending_ = false;
};

}  // namespace scanpaint::render
