#pragma once
// Painting a mesh with a tracked brush (paper §4.2–§4.4).
//
// paint_sample() paints one sample once. A Canvas keeps what repeated painting needs: the spatial index
// (voxel hash, topology, Embree queries), the brush, the stroke in progress and the undo history.
//
// A stroke is a run of samples. Each sample after the first sweeps the brush from the previous pose to the
// new one (see sweep.h), so paint has no gaps at any stylus speed. Within a stroke every vertex keeps the
// largest alpha any sample gave it and shows its colour from the start of the stroke composited with that
// alpha, so overlapping samples never blend a vertex twice (a blend stroke does not darken where its samples
// overlap) and the result does not depend on how finely the tracker sampled the stroke. Strokes composite
// over each other as usual.
//
// Painting is deterministic: the same mesh, brushes and poses give bit-identical colours, whatever the
// thread count. A sample costs time in proportion to the vertices near the brush, never to the mesh: every
// per-vertex scratch array is allocated once and reset through generation stamps and touched lists.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/mesh.h"
#include "core/progress.h"
#include "core/remesh.h"
#include "paint/brush.h"
#include "paint/sweep.h"
#include "paint/undo.h"

namespace scanpaint {
class VoxelHash;
class EditableTopology;
}  // namespace scanpaint
namespace scanpaint::spatial {
class SurfaceQuery;
class LocalOcclusionIndex;
}  // namespace scanpaint::spatial

namespace scanpaint::paint {

//! What one sample, undo or redo changed: the vertices whose colour, coefficients or geometry changed, and
//! every triangle using one of them (what the renderer re-uploads and the journal records). Each index
//! appears once; the order is unspecified but deterministic.
struct ChangeSet {
  std::vector<std::uint32_t> vertices;
  std::vector<std::uint32_t> triangles;
  //! Positions (and normals) of the listed vertices changed.
  bool geometry = false;
  //! Vertex or face counts changed: every array must be taken afresh.
  bool topology = false;
  bool empty() const { return vertices.empty() && !topology; }
  void clear() {
    vertices.clear();
    triangles.clear();
    geometry = topology = false;
  }
};

struct SampleStats {
  std::size_t candidates = 0;  //!< vertices tested against the swept volume
  std::size_t in_volume = 0;   //!< inside it
  std::size_t filled = 0;      //!< reached by the fill (all of in_volume for volume fill)
  //! Also passed the occlusion test with more alpha than the stroke had given them so far (vertices the
  //! stroke already covers as strongly are skipped, rays included).
  std::size_t painted = 0;
  std::size_t rays = 0;     //!< occlusion rays cast (visible occlusion)
  std::size_t changed = 0;  //!< whose stored value changed
  int substeps = 0;         //!< of the sweep (0: exact capsule or a single pose)
  std::size_t moved = 0;    //!< vertices displaced (displacement brush)
  std::size_t splits = 0;   //!< edges split (displacement brush, refinement)
  //! Faces the displacement brush's visible test held in its local index (a superset of every possible
  //! blocker), and how many of them it built into a BVH this sample (the rest were kept or refitted).
  std::size_t occlusion_faces = 0;
  std::size_t occlusion_built = 0;
};

struct CanvasOptions {
  //! Undo and redo history together stay within this many bytes (oldest strokes are dropped).
  std::size_t undo_budget_bytes = std::size_t{256} << 20;
  //! Reports the index builds (topology, voxel hash, Embree), which take seconds on huge meshes.
  const Progress* progress = nullptr;
  //! The displacement brush's `visible` test casts its rays against the faces near the stroke (a local index
  //! kept for the stroke, see apply_local_occlusion) rather than the whole mesh's ray index, which would need
  //! every changed face committed first. Both give the same answer; false is for tests and benchmarks that
  //! compare the two.
  bool local_displacement_occlusion = true;
};

//! Not thread-safe: one thread paints (the occlusion test fans out over TBB inside paint()).
class Canvas {
 public:
  //! Paints `mesh`, which must outlive the canvas and not be resized except through it. Gives the mesh
  //! colours (white) if it has none and vertex normals if it has none; builds the index. Throws InvalidInput
  //! for an invalid mesh (see Mesh::validate) or brush.
  Canvas(Mesh& mesh, const Brush& brush, const CanvasOptions& options = {});
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  //! Replaces the brush; ends the stroke in progress first. May rebuild the voxel hash when the brush size
  //! changes a lot, build the Embree index when the brush first needs it (visible occlusion, glue) and give
  //! the mesh lighting coefficients when it paints them. Throws InvalidInput for an invalid brush (the canvas
  //! keeps its previous brush).
  void set_brush(const Brush& brush);
  const Brush& brush() const { return brush_; }

  //! Starts a stroke (ending one in progress). paint() starts one by itself when none is in progress.
  void begin_stroke();
  //! Paints one sample of the current stroke at `sensor_pose` (mesh coordinates; with glue the tip moves to
  //! the closest point of the mesh). Modifies mesh colours (and coefficients); a displacement brush modifies
  //! positions and normals instead, and it and refinement split triangles: rewritten in place and appended,
  //! with new vertices appended (original vertices keep their indices). The index follows incrementally. The
  //! result is valid until the next call on this canvas. Throws InvalidInput for a non-finite or non-unit
  //! pose.
  const ChangeSet& paint(const BrushPose& sensor_pose);
  //! Ends the stroke and records it for undo (if it changed anything).
  void end_stroke();
  bool in_stroke() const { return in_stroke_; }
  //! The brush pose of the last sample painted in this stroke, after glue.
  const std::optional<BrushPose>& last_pose() const { return last_pose_; }
  const SampleStats& last_stats() const { return stats_; }

  //! Ends the stroke in progress, then undoes the newest step; the result says what changed (empty when
  //! there was nothing to undo).
  const ChangeSet& undo();
  const ChangeSet& redo();
  bool can_undo() const;
  bool can_redo() const;
  const UndoHistory& history() const { return history_; }
  //! Ends the stroke in progress and replaces the undo history with one rebuilt elsewhere (journal recovery),
  //! whose steps must fit the mesh as it is now.
  void replace_history(UndoHistory history);

  //! Records, as one undo step, an edit the caller has already made to the mesh; `previous` holds the values
  //! it replaced (see MeshDelta). Ends the stroke in progress and brings the index up to date with moved or
  //! appended geometry. Throws InvalidInput when the delta does not fit the mesh.
  const ChangeSet& record_edit(MeshDelta previous);

  const Mesh& mesh() const { return mesh_; }
  //! Where glue moves a tip at p: the closest point of the mesh (p itself for a mesh without faces).
  //! Throws InvalidInput for a non-finite p.
  Vec3f glue_point(const Vec3f& p);
  //! Current voxel edge of the index (chosen from the brush reach).
  float voxel_size() const;
  //! The incrementally maintained index (for checks against one rebuilt from scratch).
  const EditableTopology& topology() const { return *topology_; }
  const VoxelHash& voxel_hash() const { return *voxels_; }
  //! The ray index brought up to date with the mesh, or nullptr when no brush so far needed one.
  const spatial::SurfaceQuery* ray_index();
  //! Bytes of index and scratch memory held by the canvas (not the mesh, the undo history or Embree's BVH).
  std::size_t memory_bytes() const;

 private:
  struct InsideVertex {
    std::uint32_t vertex;
    float s;             // sweep parameter of the governing pose
    float tip_distance;  // to that pose's tip
    bool facing;
  };
  struct PendingPaint {
    std::uint32_t slot;  // into inside_
    float alpha;
    Rgba8 paint;
  };
  struct StrokeVertex {
    std::uint32_t vertex;
    Rgba8 start_color;
    Material start_material;
    float alpha;  // the largest alpha of the stroke so far
  };
  struct StrokeGeometry {
    std::uint32_t vertex;
    Vec3f position, normal;  // at the start of the stroke
  };
  struct StrokeFace {
    std::uint32_t face;
    Triangle triangle;     // at the start of the stroke
    Triangle uv_triangle;  // its texture coordinates then (a mesh with UVs)
  };
  void rebuild_index();
  void ensure_voxel_hash();
  void ensure_surface_query();
  std::uint32_t next_generation();
  void collect_inside();
  void flood_fill();
  void seed_from_ray(const BrushPose& pose);
  void weigh_paint();
  void apply_occlusion();
  void apply_local_occlusion();
  void grow_local_occlusion(const Aabb& near);
  void reset_local_occlusion();
  template <class Query>
  void cast_occlusion_rays(const Query& query);
  void lay_paint();
  void collect_triangles(ChangeSet& changes, std::uint32_t generation);
  void changes_from_delta(const MeshDelta& delta, bool counts_changed);
  void refresh_geometry(const MeshDelta& delta, bool counts_changed);
  // Geometry (canvas_geometry.cpp).
  spatial::SurfaceQuery& surface();
  //! The closest point of the mesh to p found through the voxel hash and the topology (exact, as the
  //! longest-edge bound proves no face was missed), or nullopt when p is far from the surface. Lets glue
  //! work while the ray index waits for a commit (displacement changes faces every sample).
  std::optional<Vec3f> local_closest_point(const Vec3f& p);
  void note_edges_of(std::span<const std::uint32_t> vertices);
  void grow_scratch();
  void remember_geometry(std::uint32_t v);
  void remember_face(std::uint32_t f, const Triangle& before, const Triangle& uv_before);
  //! Brings undo, the voxel hash, edit_faces_, scratch and stats up to split_record_ (after a split pass).
  void absorb_splits();
  bool refine_under_brush();
  void weigh_displacement();
  void displace();
  void finish_geometry_sample(bool recompute_normals);

  friend ChangeSet paint_sample(Mesh&, const Brush&, const BrushPose&, const std::optional<BrushPose>&);
  BrushPose glued(const BrushPose& sensor_pose);
  const ChangeSet& paint_segment(const BrushPose& from, const BrushPose& to);
  //! Sets the volume and filter of the next sample from its force (Brush::pressure).
  void apply_pressure(float force);

  Mesh& mesh_;
  CanvasOptions options_;
  Brush brush_;
  //! The brush's volume at the current sample's size (brush_.shape scaled by size_factor_ under pressure).
  std::unique_ptr<BrushVolume> volume_;
  float size_factor_ = 1.0f;
  //! brush_.filter with the current sample's pressure alpha.
  Filter sample_filter_;
  BrushSweep sweep_;
  std::unique_ptr<EditableTopology> topology_;
  std::unique_ptr<VoxelHash> voxels_;
  float base_voxel_size_ = 0;
  float mean_edge_length_ = 0;
  //! An upper bound on every edge's length (a running maximum over edits), for the local closest-point
  //! search of glue: a face closer than d to a point has a corner within d + longest_edge_ of it.
  float longest_edge_ = 0;
  std::unique_ptr<spatial::SurfaceQuery> surface_;
  // The displacement brush's local occlusion index, kept for one stroke: while local_box_ is not empty, every
  // face of the mesh whose box meets local_box_ is held, at its triangle as of the last catch-up, and
  // local_edits_ lists the faces changed since (moved corners, rewritten, appended).
  std::unique_ptr<spatial::LocalOcclusionIndex> local_occlusion_;
  Aabb local_box_;
  std::vector<std::uint32_t> local_edits_;
  std::vector<std::uint32_t> local_faces_;  // scratch
  std::vector<std::uint32_t> local_fresh_;  // scratch

  // Per-vertex and per-face scratch, allocated once; an entry is current when its stamp is the generation.
  std::vector<std::uint32_t> vertex_stamp_;
  //! inside_slot_ of a vertex not in the brush.
  static constexpr std::uint32_t kOutside = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> inside_slot_;  // index into inside_, or kOutside
  std::vector<std::uint32_t> face_stamp_;
  std::vector<std::uint32_t> stroke_slot_;  // sparse set into stroke_: valid when stroke_[slot].vertex == v
  std::uint32_t generation_ = 0;

  // Per-sample lists (reused).
  std::vector<InsideVertex> inside_;
  std::vector<std::uint32_t> selected_;  // indices into inside_ that the fill reached and occlusion passed
  std::vector<std::uint8_t> reached_;
  std::vector<std::uint32_t> queue_;
  std::vector<PendingPaint> pending_;  // selected vertices whose alpha would rise
  std::vector<std::uint8_t> blocked_;
  ChangeSet changes_;
  SampleStats stats_;

  bool in_stroke_ = false;
  std::optional<BrushPose> last_pose_;
  std::vector<StrokeVertex> stroke_;
  // Geometry of the stroke: counts at its start, and the starting values of what it moved or rewrote.
  std::size_t stroke_vertex_count_ = 0, stroke_face_count_ = 0, stroke_uv_count_ = 0;
  std::vector<StrokeGeometry> stroke_geometry_;
  std::vector<std::uint32_t> geometry_slot_;  // sparse set into stroke_geometry_
  std::vector<StrokeFace> stroke_faces_;
  std::vector<std::uint32_t> face_slot_;  // sparse set into stroke_faces_
  // Per-sample geometry scratch.
  std::vector<std::uint32_t> moved_;       // vertices displaced this sample
  std::vector<std::uint32_t> edit_faces_;  // faces rewritten or appended this sample
  EdgeSplitRecord split_record_;
  EdgeSplitScratch split_scratch_;
  std::vector<std::uint32_t> region_vertices_;  // refinement's seeds
  std::vector<std::uint32_t> normal_vertices_;
  std::vector<std::uint32_t> ray_faces_;
  UndoHistory history_;
};

//! Paints one sample on `mesh` with `brush` at `sensor_pose`, swept from `previous` when given (one segment
//! of a stroke). Builds a throw-away index (O(mesh) work; use a Canvas to paint repeatedly). Gives the mesh
//! colours and normals when it has none. Throws as Canvas.
ChangeSet paint_sample(Mesh& mesh, const Brush& brush, const BrushPose& sensor_pose,
                       const std::optional<BrushPose>& previous = std::nullopt);

}  // namespace scanpaint::paint
