#pragma once
// Which triangles a frame must draw. The paper (§4.2) redraws only the triangles in which at least one vertex
// was painted; with a depth buffer that needs the last frame's colour, depth and the triangle that won each
// pixel kept offscreen. LazyRedraw is the backend-independent part: it follows what was uploaded since the
// last frame and decides, per frame, between a full redraw and a lazy one over the kept frame, and which
// triangles the lazy one draws. GlRenderer and NullRenderer both use it, so they agree on every decision.
//
// A frame is lazy only when everything but vertex colours and materials is exactly as in the kept frame:
// the same FrameDesc (size, matrices, background, ambient, mesh shown, no wireframe), no upload_mesh() and
// no position or normal upload and no texel upload since, and at most `max_touched_fraction` of the triangles touched. Anything
// else is drawn in full (and kept for the next frame).

#include <cstdint>
#include <span>
#include <vector>

#include "core/mesh.h"
#include "core/topology.h"
#include "render/renderer.h"

namespace scanpaint::render {

//! Why a frame was drawn in full.
enum class FullReason : std::uint8_t {
  none,             //!< the frame was lazy
  no_kept_frame,    //!< the first frame, or the last one could not be kept (no mesh, wireframe)
  frame_changed,    //!< camera, viewport size or another FrameDesc field differs from the kept frame
  geometry,         //!< upload_mesh() or positions/normals uploaded since the kept frame
  too_many_touched, //!< more triangles touched than the threshold
  texture,          //!< texels uploaded since the kept frame (upload_texels)
  not_lazy_state,   //!< a frame that is never drawn lazily (wireframe, mesh hidden, nothing uploaded)
  disabled,         //!< lazy redraw is switched off in the renderer
};
const char* to_string(FullReason reason);

struct RedrawPlan {
  FrameKind kind = FrameKind::full;
  FullReason reason = FullReason::no_kept_frame;
  //! A lazy frame's triangles: every face with a vertex uploaded since the kept frame, in increasing order.
  std::span<const std::uint32_t> faces;
  //! Their vertex indices, three per face in the same order (what the lazy pass draws).
  std::span<const std::uint32_t> indices;
};

class LazyRedraw {
 public:
  explicit LazyRedraw(double max_touched_fraction = 1.0 / 3.0) : max_fraction_(max_touched_fraction) {}

  //! The mesh was uploaded whole: builds the vertex-to-face adjacency (4 bytes per vertex and 12 per face,
  //! kept while the mesh is); the next frame is full.
  void mesh_uploaded(const Mesh& mesh);
  //! Attributes of these vertices were uploaded. Colours and materials make their faces touched; positions
  //! or normals make the next frame full.
  //! The touched faces are collected here, with their vertex indices from `mesh`, so that no copy of the
  //! triangles is kept.
  void ranges_uploaded(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes);
  //! Texels of a texture were uploaded: the next frame is full (the faces they show are not followed).
  void texels_uploaded() { texture_changed_ = true; }
  //! The next frame is full (e.g. the kept buffers were lost).
  void invalidate() { kept_ = false; }

  //! Decides the next frame. The faces stay valid until the next call of any other member.
  RedrawPlan plan(const FrameDesc& frame);
  //! The frame was drawn as planned; `kept` says whether the backend kept it for the next lazy frame.
  void frame_drawn(const FrameDesc& frame, bool kept);

  std::size_t face_count() const { return face_count_; }

 private:
  double max_fraction_;
  std::size_t face_count_ = 0;
  Csr vertex_faces_;
  bool kept_ = false;
  bool geometry_changed_ = false;
  bool texture_changed_ = false;
  FrameDesc kept_frame_;
  void forget_touched();

  //! Touched faces (unsorted until plan()) with their corners; marked in face_marked_.
  struct TouchedFace {
    std::uint32_t face;
    std::uint32_t a, b, c;
  };
  std::vector<TouchedFace> touched_;
  bool too_many_ = false;
  std::vector<bool> face_marked_;
  std::vector<std::uint32_t> faces_;
  std::vector<std::uint32_t> indices_;
};

//! True when the two frames draw the same pixels for the same mesh (every field compared exactly).
bool same_frame(const FrameDesc& a, const FrameDesc& b);

}  // namespace scanpaint::render
