#include "render/null_renderer.h"

#include <string>

#include "core/errors.h"

namespace scanpaint::render {

void check_ranges(const Mesh& mesh, std::size_t uploaded_vertex_count, std::span<const VertexRange> ranges) {
  if (mesh.vertex_count() != uploaded_vertex_count)
    throw InvalidInput("partial upload of a mesh with " + std::to_string(mesh.vertex_count()) +
                       " vertices, but the GPU holds " + std::to_string(uploaded_vertex_count) +
                       " (upload the whole mesh after a topology change)");
  for (const VertexRange& r : ranges) {
    if (static_cast<std::uint64_t>(r.first) + r.count > uploaded_vertex_count)
      throw InvalidInput("vertex range [" + std::to_string(r.first) + ", " + std::to_string(r.first + r.count) +
                         ") is outside the " + std::to_string(uploaded_vertex_count) + " uploaded vertices");
  }
}

std::uint64_t full_upload_bytes(const Mesh& mesh, const GpuMeshLayout& layout) {
  const std::uint64_t vertices = layout.textured ? layout.gpu_vertex_count() : mesh.vertex_count();
  return vertices * (vertex_bytes(attribute::kAll) + (layout.textured ? kUvBytes : 0)) +
         static_cast<std::uint64_t>(mesh.face_count()) * kIndexBytesPerTriangle;
}

std::uint64_t full_upload_bytes(const Mesh& mesh) {
  if (!drawn_textured(mesh))
    return static_cast<std::uint64_t>(mesh.vertex_count()) * vertex_bytes(attribute::kAll) +
           static_cast<std::uint64_t>(mesh.face_count()) * kIndexBytesPerTriangle;
  return full_upload_bytes(mesh, build_gpu_layout(mesh));
}

std::uint64_t full_texture_bytes(const Mesh& mesh) {
  if (!drawn_textured(mesh)) return 0;
  std::uint64_t bytes = 0;
  for (const Texture& t : mesh.textures) bytes += static_cast<std::uint64_t>(t.texel_count()) * sizeof(Rgba8);
  return bytes;
}

void check_texel_rects(const Mesh& mesh, std::uint32_t texture, std::span<const std::pair<int, int>> uploaded_sizes,
                       std::span<const TexelRect> rects) {
  if (texture >= uploaded_sizes.size() || texture >= mesh.textures.size())
    throw InvalidInput("texel upload to texture " + std::to_string(texture) + ", but the GPU holds " +
                       std::to_string(uploaded_sizes.size()) + " textures of this mesh (upload the mesh first)");
  const Texture& t = mesh.textures[texture];
  const auto [width, height] = uploaded_sizes[texture];
  if (t.width != width || t.height != height || t.texels.size() != t.texel_count())
    throw InvalidInput("texel upload to texture " + std::to_string(texture) + " (" + t.name + ") of " +
                       std::to_string(t.width) + "x" + std::to_string(t.height) + ", but the GPU holds it at " +
                       std::to_string(width) + "x" + std::to_string(height) + " (upload the whole mesh after a resize)");
  for (const TexelRect& r : rects) {
    if (r.x < 0 || r.y < 0 || r.width < 0 || r.height < 0 || r.x > width - r.width || r.y > height - r.height)
      throw InvalidInput("texel rectangle at " + std::to_string(r.x) + "," + std::to_string(r.y) + " of " +
                         std::to_string(r.width) + "x" + std::to_string(r.height) + " is outside texture " +
                         std::to_string(texture) + " (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  }
}

void NullRenderer::upload_mesh(const Mesh& mesh) {
  mesh.validate();
  vertex_count_ = mesh.vertex_count();
  face_count_ = mesh.face_count();
  uploaded_ = true;
  lazy_.mesh_uploaded(mesh);
  layout_ = build_gpu_layout(mesh);
  texture_sizes_.clear();
  if (layout_.textured)
    for (const Texture& t : mesh.textures) texture_sizes_.emplace_back(t.width, t.height);
  counters_.mesh_bytes += full_upload_bytes(mesh, layout_);
  counters_.texture_bytes += full_texture_bytes(mesh);
  ++counters_.full_uploads;
}

void NullRenderer::upload_ranges(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) {
  if (!uploaded_) throw InvalidInput("partial upload before the mesh was uploaded");
  check_ranges(mesh, vertex_count_, ranges);
  const std::size_t per_vertex = vertex_bytes(attributes);
  for (const VertexRange& r : ranges) {
    // Seam copies of a textured mesh's vertices are sent as one more range per attribute (gpu_layout.h).
    const VertexRange copies = layout_.copies_of(r);
    counters_.mesh_bytes += static_cast<std::uint64_t>(r.count + copies.count) * per_vertex;
    for (std::uint32_t bit = 1; bit <= attribute::kMaterials; bit <<= 1)
      if (attributes & bit) counters_.range_uploads += copies.count > 0 ? 2 : 1;
  }
  range_uploads_.push_back({{ranges.begin(), ranges.end()}, attributes});
  lazy_.ranges_uploaded(mesh, ranges, attributes);
}

void NullRenderer::upload_texels(const Mesh& mesh, std::uint32_t texture, std::span<const TexelRect> rects) {
  if (!uploaded_) throw InvalidInput("texel upload before the mesh was uploaded");
  check_texel_rects(mesh, texture, texture_sizes_, rects);
  TexelUpload upload{texture, {}};
  for (const TexelRect& r : rects) {
    if (r.width == 0 || r.height == 0) continue;
    counters_.texture_bytes += static_cast<std::uint64_t>(r.width) * static_cast<std::uint64_t>(r.height) * sizeof(Rgba8);
    ++counters_.texel_rects;
    upload.rects.push_back(r);
  }
  if (upload.rects.empty()) return;
  texel_uploads_.push_back(std::move(upload));
  lazy_.texels_uploaded();
}

void NullRenderer::draw(const FrameDesc& frame, const Overlay& overlay) {
  counters_.overlay_bytes += (overlay.lines.size() + overlay.triangles.size()) * sizeof(OverlayVertex);
  ++counters_.frames;
  const RedrawPlan plan = lazy_.plan(frame);
  const bool mesh_drawn = frame.draw_mesh && face_count_ > 0;
  counters_.last_kind = plan.kind;
  counters_.last_triangles = plan.kind == FrameKind::lazy ? plan.faces.size() : mesh_drawn ? face_count_ : 0;
  counters_.triangles_drawn += counters_.last_triangles;
  if (plan.kind == FrameKind::lazy) ++counters_.lazy_frames;
  last_reason_ = plan.reason;
  lazy_.frame_drawn(frame, mesh_drawn && !frame.wireframe);
  frames_.push_back(frame);
  last_overlay_ = overlay;
}

RgbaImage NullRenderer::read_pixels() {
  if (frames_.empty()) return {};
  const FrameDesc& f = frames_.back();
  return RgbaImage(f.width, f.height, f.background);
}

}  // namespace scanpaint::render
