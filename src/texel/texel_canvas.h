#pragma once
// Texel painting (issue 15): the vertex painter's brushes applied to the texels of a mesh's textures.
//
// A TexelCanvas paints Mesh::textures the way paint::Canvas paints vertex colours, with the same brush
// (paint::Brush): the same volumes and sweeps, fills, occlusion, filters, colour sources and per-stroke
// coverage (a texel keeps the largest alpha any sample of the stroke gave it, composited over its value at the
// start of the stroke). Each texel is painted as the vertex painter would paint a vertex at the texel's
// surface point with the texel's interpolated normal: the same containment test, governing pose, tip
// distance, facing test, occlusion ray (same epsilon), filter alpha and colour look-up. A texel at a
// vertex's position gets the vertex's paint exactly, except where the flood fill's connectivity differs
// (below). Since paint follows surface points, the same point in two UV charts (a seam) gets the same paint.
//
// What differs from the vertex canvas:
// - Fill::flood floods faces, not vertices: from the face of the seed texel (the paintable texel nearest the
//   brush ray, as the vertex painter's seed vertex) over faces sharing an edge, where the neighbour has
//   texels inside the volume and some point of the shared edge (nine evenly spaced samples) is inside it;
//   the reached faces' texels inside the volume are filled. It matches the vertex flood wherever the
//   volume meets the surface in one piece per face (always for a mesh fine against the brush).
// - Channels: only the colour channel; the texture holds no lighting coefficients (a brush painting specular
//   or shininess is refused). Displacement is refused (it moves geometry; use the vertex canvas). Brush::refine
//   is ignored: a texture's resolution does not depend on the mesh.
// - Gutter texels (texel_map.h) are not painted: after each sample every gutter texel near a changed tile
//   takes its source texel's value (dilation), so bilinear filtering and mipmaps see no seam. Those without a
//   source (a UV triangle too small to cover a texel centre) are painted by their own point.
//
// Undo and redo keep, per stroke, the values of the tiles it changed (kTileSize² texels each) before it.
// Dirty rectangles: every texel changed by paint, undo, redo or dilation is reported once through
// take_dirty_rects(), one rectangle per touched tile (the box of its changed texels), for the renderer's
// glTexSubImage2D.
//
// Not built yet: the session journal and crash recovery of texel strokes, and the renderer's upload of the
// dirty rectangles (the API is here).
//
// The mesh's positions, normals, triangles and UVs must not change while the canvas lives (it rasterized
// them once); its textures change only through the canvas (or call dilate_all() after loading new texels).
// Not thread-safe: one thread paints (the containment tests and occlusion rays fan out over TBB). Deterministic: the same mesh,
// brush and poses give bit-identical textures whatever the thread count. A sample costs time in proportion to
// the texels near the brush, not to the texture size.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "core/mesh.h"
#include "paint/brush.h"
#include "paint/sweep.h"
#include "texel/texel_map.h"

namespace scanpaint::spatial {
class SurfaceQuery;
}

namespace scanpaint::texel {

//! A rectangle of texels of one texture that changed: columns x..x+width-1, rows y..y+height-1 (row 0 at
//! the top, as Texture::texels), for glTexSubImage2D.
struct DirtyRect {
  std::uint32_t texture = 0;
  int x = 0, y = 0, width = 0, height = 0;
  friend bool operator==(const DirtyRect&, const DirtyRect&) = default;
};

struct TexelSampleStats {
  std::size_t candidates = 0;  //!< texels tested against the swept volume
  std::size_t in_volume = 0;   //!< inside it
  std::size_t filled = 0;      //!< reached by the fill
  std::size_t painted = 0;     //!< also passed occlusion with more alpha than the stroke had given them
  std::size_t rays = 0;        //!< occlusion rays cast
  std::size_t changed = 0;     //!< texels whose value changed (painted ones; gutter copies not counted)
  std::size_t dilated = 0;     //!< gutter texels whose value changed by dilation
  int substeps = 0;            //!< of the sweep
};

struct TexelCanvasOptions {
  //! Undo and redo history together stay within this many bytes (oldest strokes are dropped).
  std::size_t undo_budget_bytes = std::size_t{256} << 20;
  TexelMapOptions map;
};

class TexelCanvas {
 public:
  //! Rasterizes the mesh's UVs (build_texel_map) and prepares to paint its textures with `brush`. Gives the
  //! mesh vertex normals if it has none. Throws InvalidInput for a mesh without UVs or textures, an invalid
  //! mesh, or a brush the texel canvas cannot paint (see the header comment).
  TexelCanvas(Mesh& mesh, const paint::Brush& brush, const TexelCanvasOptions& options = {});
  ~TexelCanvas();
  TexelCanvas(const TexelCanvas&) = delete;
  TexelCanvas& operator=(const TexelCanvas&) = delete;

  //! Replaces the brush; ends the stroke in progress first. Throws InvalidInput (keeping the old brush).
  void set_brush(const paint::Brush& brush);
  const paint::Brush& brush() const { return brush_; }

  void begin_stroke();
  //! Paints one sample at `sensor_pose` (mesh coordinates; with glue the tip moves to the closest point of
  //! the mesh), swept from the stroke's previous sample. Returns the indices (into map().tiles()) of the tiles
  //! whose texels changed, each once; valid until the next call. Throws InvalidInput for a non-finite or
  //! non-unit pose.
  const std::vector<std::uint32_t>& paint(const paint::BrushPose& sensor_pose);
  //! Ends the stroke and records it for undo (if it changed anything).
  void end_stroke();
  bool in_stroke() const { return in_stroke_; }
  const TexelSampleStats& last_stats() const { return stats_; }

  //! Ends the stroke in progress, then undoes / redoes a stroke; the tiles whose texels changed.
  const std::vector<std::uint32_t>& undo();
  const std::vector<std::uint32_t>& redo();
  bool can_undo() const { return !undo_.empty() || (in_stroke_ && !stroke_tiles_.empty()); }
  bool can_redo() const { return !in_stroke_ && !redo_.empty(); }
  std::size_t undo_depth() const { return undo_.size(); }
  std::size_t history_bytes() const { return history_bytes_; }

  //! Gives every gutter texel its source texel's value (after the caller changed texels directly). The
  //! changed texels are reported as dirty; not recorded for undo.
  void dilate_all();

  //! Every rectangle changed since the last call (one per touched tile, its texels' box), and forgets them.
  std::vector<DirtyRect> take_dirty_rects();

  const TexelMap& map() const { return map_; }
  const Mesh& mesh() const { return mesh_; }
  //! Bytes held by the texel map, the per-tile scratch and the stroke records (not the undo history).
  std::size_t memory_bytes() const;

 private:
  struct InsideTexel {
    std::uint32_t tile;
    std::uint16_t entry;
    bool facing;
    float s, tip_distance;
  };
  struct Pending {
    std::uint32_t slot;  // into inside_
    float alpha;
    Rgba8 paint;
  };
  struct StrokeTile {
    std::uint32_t tile;
    std::vector<Rgba8> start;   // kTileTexels values at the stroke's start (outside the image: unused)
    std::vector<float> alpha;   // the largest alpha the stroke gave each texel
  };
  struct TileDelta {
    std::uint32_t tile;
    std::vector<Rgba8> texels;  // the other side's values
  };
  using Step = std::vector<TileDelta>;

  static void validate_texel_brush(const paint::Brush& brush);
  std::uint32_t next_generation();
  paint::BrushPose glued(const paint::BrushPose& sensor_pose);
  void apply_pressure(float force);
  void collect_inside();
  void flood_fill();
  void seed_from_ray(const paint::BrushPose& pose, std::vector<std::uint32_t>& seeds);
  void ensure_face_adjacency();
  bool edge_meets_volume(std::uint32_t a, std::uint32_t b) const;
  void weigh_paint();
  void apply_occlusion();
  void lay_paint();
  void dilate_near_changed();
  bool dilate_tile(std::uint32_t tile);
  StrokeTile& stroke_tile(std::uint32_t tile);
  Rgba8& texel(std::uint32_t tile, int entry);
  void note_change(std::uint32_t tile, int entry);
  void note_tile_rect(std::uint32_t tile);
  void swap_step(Step& step);
  void enforce_budget();
  static std::size_t step_bytes(const Step& step);

  Mesh& mesh_;
  TexelCanvasOptions options_;
  paint::Brush brush_;
  TexelMap map_;
  std::unique_ptr<paint::BrushVolume> volume_;
  float size_factor_ = 1.0f;
  paint::Filter sample_filter_;
  paint::BrushSweep sweep_;
  std::unique_ptr<spatial::SurfaceQuery> surface_;
  float occlusion_epsilon_ = 0;
  // Faces sharing an edge (CSR), built when a flood fill first needs it.
  std::vector<std::uint32_t> adjacency_offsets_, adjacency_;

  std::vector<std::uint32_t> block_stamp_;
  std::vector<std::uint32_t> face_stamp_;
  std::vector<std::uint32_t> tile_stamp_;
  std::uint32_t generation_ = 0;

  std::vector<InsideTexel> inside_;
  std::vector<std::uint32_t> block_list_;     // blocks under the brush this sample
  std::vector<InsideTexel> block_scratch_;    // kBlockSize² entries per listed block
  std::vector<std::uint32_t> block_found_, block_tested_;
  std::vector<std::uint32_t> selected_;
  std::vector<Pending> pending_;
  std::vector<std::uint8_t> blocked_;
  std::vector<std::uint32_t> changed_tiles_;
  // Flood scratch: inside texels by face.
  std::vector<std::uint32_t> face_first_;  // per face: first index into by_face_ (valid when stamped)
  std::vector<std::uint32_t> face_count_;
  std::vector<std::uint32_t> by_face_;
  std::vector<std::uint32_t> face_queue_;
  std::vector<std::uint32_t> reached_faces_;
  TexelSampleStats stats_;

  bool in_stroke_ = false;
  std::optional<paint::BrushPose> last_pose_;
  std::vector<std::uint32_t> stroke_slot_;  // per tile, sparse set into stroke_tiles_
  std::vector<StrokeTile> stroke_tiles_;
  std::vector<StrokeTile> spare_tiles_;     // buffers kept for reuse

  std::deque<Step> undo_;
  std::vector<Step> redo_;
  std::size_t history_bytes_ = 0;

  struct Rect {
    int x0, y0, x1, y1;  // inclusive
  };
  std::vector<Rect> dirty_rect_;            // per tile, valid when listed in dirty_tiles_
  std::vector<std::uint8_t> dirty_flag_;
  std::vector<std::uint32_t> dirty_tiles_;
};

}  // namespace scanpaint::texel
