#include "render/mesh_sync.h"

#include <algorithm>

namespace scanpaint::render {

std::size_t vertex_bytes(std::uint32_t attributes) {
  std::size_t bytes = 0;
  if (attributes & attribute::kPositions) bytes += kPositionBytes;
  if (attributes & attribute::kNormals) bytes += kNormalBytes;
  if (attributes & attribute::kColors) bytes += kColorBytes;
  if (attributes & attribute::kMaterials) bytes += kMaterialBytes;
  return bytes;
}

std::vector<VertexRange> coalesce_ranges(std::vector<std::uint32_t>& vertices, std::uint32_t max_gap) {
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  std::vector<VertexRange> ranges;
  for (const std::uint32_t v : vertices) {
    if (!ranges.empty()) {
      VertexRange& last = ranges.back();
      const std::uint64_t end = static_cast<std::uint64_t>(last.first) + last.count;
      if (static_cast<std::uint64_t>(v) <= end + max_gap) {
        last.count = v - last.first + 1;
        continue;
      }
    }
    ranges.push_back({v, 1});
  }
  return ranges;
}

void MeshSync::mark_vertices(std::span<const std::uint32_t> vertices, std::uint32_t attributes) {
  if (vertices.empty() || attributes == 0) return;
  dirty_.insert(dirty_.end(), vertices.begin(), vertices.end());
  dirty_attributes_ |= attributes;
}

void MeshSync::mark_texels(std::uint32_t texture, std::span<const TexelRect> rects) {
  if (rects.empty()) return;
  if (dirty_texels_.size() <= texture) dirty_texels_.resize(static_cast<std::size_t>(texture) + 1);
  dirty_texels_[texture].insert(dirty_texels_[texture].end(), rects.begin(), rects.end());
  texels_pending_ = true;
}

FrameUpload MeshSync::flush(Renderer& renderer, const Mesh& mesh) {
  FrameUpload result;
  const std::uint64_t before = renderer.counters().mesh_bytes;
  const std::uint64_t texture_before = renderer.counters().texture_bytes;
  if (full_pending_) {
    renderer.upload_mesh(mesh);
    result.full = true;
    result.vertices_touched = mesh.vertex_count();
    result.ranges = 1;
  } else if (!dirty_.empty()) {
    std::erase_if(dirty_, [&](std::uint32_t v) { return v >= mesh.vertex_count(); });
    const std::vector<VertexRange> ranges = coalesce_ranges(dirty_, max_gap_);
    result.vertices_touched = dirty_.size();
    result.ranges = ranges.size();
    if (!ranges.empty()) renderer.upload_ranges(mesh, ranges, dirty_attributes_);
  }
  if (!result.full && texels_pending_) {
    // Textures beyond the mesh's can only be of a mesh since replaced (and then a full upload is pending).
    for (std::size_t t = 0; t < dirty_texels_.size() && t < mesh.textures.size(); ++t) {
      if (dirty_texels_[t].empty()) continue;
      renderer.upload_texels(mesh, static_cast<std::uint32_t>(t), dirty_texels_[t]);
      result.texel_rects += dirty_texels_[t].size();
    }
  }
  for (std::vector<TexelRect>& rects : dirty_texels_) rects.clear();
  texels_pending_ = false;
  full_pending_ = false;
  dirty_.clear();
  dirty_attributes_ = 0;
  result.bytes = renderer.counters().mesh_bytes - before;
  result.texture_bytes = renderer.counters().texture_bytes - texture_before;
  return result;
}

}  // namespace scanpaint::render
