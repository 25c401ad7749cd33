#include "render/lazy_redraw.h"

#include <algorithm>

namespace scanpaint::render {

const char* to_string(FullReason reason) {
  switch (reason) {
    case FullReason::none: return "lazy";
    case FullReason::no_kept_frame: return "no kept frame";
    case FullReason::frame_changed: return "camera or view changed";
    case FullReason::geometry: return "geometry changed";
    case FullReason::too_many_touched: return "too many triangles touched";
    case FullReason::texture: return "texture changed";
    case FullReason::not_lazy_state: return "wireframe or no mesh";
    case FullReason::disabled: return "lazy redraw off";
  }
  return "?";
}

// A field added to FrameDesc must be compared in same_frame(), or lazy frames would ignore it: this stops
// compiling when FrameDesc grows, until the field is compared and listed here.
namespace lazy_redraw_detail {
struct FrameDescFields {
  int width, height;
  Eigen::Matrix4f model, view, projection;
  Rgba8 background;
  bool draw_mesh, wireframe;
  Rgba8 wireframe_color;
  float ambient;
};
static_assert(sizeof(FrameDesc) == sizeof(FrameDescFields), "FrameDesc changed: compare the new field in same_frame()");
}  // namespace lazy_redraw_detail

bool same_frame(const FrameDesc& a, const FrameDesc& b) {
  return a.width == b.width && a.height == b.height && a.model == b.model && a.view == b.view &&
         a.projection == b.projection && a.background == b.background && a.draw_mesh == b.draw_mesh &&
         a.wireframe == b.wireframe && a.wireframe_color == b.wireframe_color && a.ambient == b.ambient;
}

void LazyRedraw::forget_touched() {
  for (const TouchedFace& t : touched_) face_marked_[t.face] = false;
  touched_.clear();
  too_many_ = false;
}

void LazyRedraw::mesh_uploaded(const Mesh& mesh) {
  face_count_ = mesh.face_count();
  vertex_faces_ = build_vertex_faces(mesh);
  touched_.clear();
  too_many_ = false;
  face_marked_.assign(face_count_, false);
  geometry_changed_ = true;
}

void LazyRedraw::ranges_uploaded(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) {
  if (attributes & (attribute::kPositions | attribute::kNormals)) {
    geometry_changed_ = true;
    forget_touched();
  }
  if (geometry_changed_ || too_many_ || !(attributes & (attribute::kColors | attribute::kMaterials))) return;
  const std::size_t limit = static_cast<std::size_t>(max_fraction_ * static_cast<double>(face_count_));
  const std::size_t rows = vertex_faces_.rows();
  const std::size_t faces = std::min(face_count_, mesh.face_count());
  for (const VertexRange& r : ranges) {
    const std::size_t end = std::min<std::size_t>(rows, static_cast<std::size_t>(r.first) + r.count);
    for (std::size_t v = r.first; v < end; ++v) {
      for (const std::uint32_t f : vertex_faces_.row(v)) {
        if (f >= faces || face_marked_[f]) continue;
        face_marked_[f] = true;
        const auto& t = mesh.triangles[f];
        touched_.push_back({f, t[0], t[1], t[2]});
      }
      if (touched_.size() > limit) {
        forget_touched();
        too_many_ = true;
        return;
      }
    }
  }
}

RedrawPlan LazyRedraw::plan(const FrameDesc& frame) {
  RedrawPlan p;
  faces_.clear();
  indices_.clear();
  if (!frame.draw_mesh || frame.wireframe || face_count_ == 0) {
    p.reason = FullReason::not_lazy_state;
  } else if (!kept_) {
    p.reason = FullReason::no_kept_frame;
  } else if (geometry_changed_) {
    p.reason = FullReason::geometry;
  } else if (!same_frame(frame, kept_frame_)) {
    p.reason = FullReason::frame_changed;
  } else if (texture_changed_) {
    p.reason = FullReason::texture;
  } else if (too_many_) {
    p.reason = FullReason::too_many_touched;
  } else {
    std::sort(touched_.begin(), touched_.end(),
              [](const TouchedFace& x, const TouchedFace& y) { return x.face < y.face; });
    faces_.reserve(touched_.size());
    indices_.reserve(3 * touched_.size());
    for (const TouchedFace& t : touched_) {
      faces_.push_back(t.face);
      indices_.insert(indices_.end(), {t.a, t.b, t.c});
    }
    p.kind = FrameKind::lazy;
    p.reason = FullReason::none;
    p.faces = faces_;
    p.indices = indices_;
  }
  return p;
}

void LazyRedraw::frame_drawn(const FrameDesc& frame, bool kept) {
  kept_ = kept;
  kept_frame_ = frame;
  geometry_changed_ = false;
  texture_changed_ = false;
  forget_touched();
}

}  // namespace scanpaint::render
