#pragma once
// Ray, occlusion and closest-point queries on a mesh's triangles, backed by Embree 3. Build once per mesh;
// after positions change everywhere, call refit() (or rebuild() after a topology change). Local edits (the
// displacement brush: a few moved vertices, split or appended faces) go through update_faces() and
// commit(): the faces named there leave the base BVH (masked by a filter, the BVH untouched) and live in a
// small overlay BVH rebuilt at each commit, until the overlay grows past max(65,536, 1/8 of the base) faces
// and a commit rebuilds everything. The index keeps its own copy of positions and triangles.
//
// Thread safety: queries are const and may run concurrently; refit/rebuild may not overlap queries.

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::spatial {

struct ClosestPoint {
  Vec3f point;                 //!< closest point on the surface
  std::uint32_t face = 0;      //!< triangle index
  float u = 0, v = 0;          //!< barycentric coordinates of point in face (w.r.t. vertices 1 and 2)
  float distance = 0;
};

struct RayHit {
  float t = 0;                 //!< distance along the (normalized) direction
  std::uint32_t face = 0;
  float u = 0, v = 0;
  Vec3f point;
};

class SurfaceQuery {
 public:
  //! Keeps a reference to mesh.positions and mesh.triangles: keep the mesh alive and unmoved.
  explicit SurfaceQuery(const Mesh& mesh);
  ~SurfaceQuery();
  SurfaceQuery(const SurfaceQuery&) = delete;
  SurfaceQuery& operator=(const SurfaceQuery&) = delete;

  //! Closest point on any triangle within max_distance; nullopt if none (or the mesh has no faces).
  std::optional<ClosestPoint> closest_point(const Vec3f& p,
                                            float max_distance = std::numeric_limits<float>::infinity()) const;
  //! Appends to faces every triangle within `radius` of p (exact point-triangle distance), in no particular
  //! order, and to distances (when given) their distances. Throws InvalidInput for a non-finite p or a NaN
  //! radius.
  void faces_within(const Vec3f& p, float radius, std::vector<std::uint32_t>& faces,
                    std::vector<float>* distances = nullptr) const;
  //! First hit along origin + t * direction for t in [t_min, t_max]. The direction is normalized
  //! internally, so t is a distance.
  std::optional<RayHit> intersect(const Vec3f& origin, const Vec3f& direction, float t_min = 0.0f,
                                  float t_max = std::numeric_limits<float>::infinity()) const;
  //! True if any triangle blocks the open segment from a to b, excluding `epsilon` at each end (so a
  //! vertex on the surface does not block itself).
  bool occluded(const Vec3f& a, const Vec3f& b, float epsilon) const;
  //! Batched occlusion test of segments from one point to many targets: blocked[i] for targets[i].
  void occluded_many(const Vec3f& from, std::span<const Vec3f> targets, float epsilon,
                     std::span<std::uint8_t> blocked) const;

  //! Positions moved, topology unchanged. Rebuilds instead when faces were updated since the last build.
  void refit();
  //! The triangles of these faces changed, or their vertices moved, or they were appended, or they are gone
  //! (index at or beyond the mesh's face count). Queries are refused (InternalError) until commit().
  void update_faces(std::span<const std::uint32_t> faces);
  //! Brings the index up to date with the mesh after update_faces (cost: the overlay's faces).
  void commit();
  bool needs_commit() const;
  //! Faces currently served by the overlay.
  std::size_t overlay_faces() const;
  //! Triangles were added or changed.
  void rebuild();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

//! Occlusion tests against a set of a mesh's faces that changes a little between uses and is kept: the
//! displacement brush's `visible` test holds the faces near a stroke in it for the whole stroke. Faces come in
//! as blocks (one Embree BVH each, built once and refitted when their faces change: corners moved, face
//! rewritten in place) and as a small fresh part (faces added one by one, e.g. appended by edge splitting),
//! rebuilt when it changes and folded into a block when it grows. Every primitive has its own three corners,
//! copied from the mesh, so a rewritten face only moves corners and never changes a BVH's topology.
//! Answers exactly as a SurfaceQuery of the whole mesh does for segments whose blockers are all held (the same
//! robust ray-triangle test on the same float corners; a block is skipped only when the segment misses its
//! inflated bounds).
class LocalOcclusionIndex {
 public:
  LocalOcclusionIndex();
  ~LocalOcclusionIndex();
  LocalOcclusionIndex(const LocalOcclusionIndex&) = delete;
  LocalOcclusionIndex& operator=(const LocalOcclusionIndex&) = delete;

  //! Holds nothing afterwards.
  void clear();
  //! Blocks are cut from what is added by a grid of cubes this wide (by face centroid), so that each is compact:
  //! a segment visits only the blocks whose bounds it meets, and a commit refits only the blocks whose faces
  //! changed. Applies to faces added afterwards. Throws InvalidInput for a size that is not positive and finite.
  void set_block_size(float size);
  //! Adds these faces of `mesh` at their current triangles as new blocks; faces already held are skipped.
  //! Throws InvalidInput for a face or vertex index out of range or a non-finite corner (the index is then
  //! as before the call).
  void add_blocks(const Mesh& mesh, std::span<const std::uint32_t> faces);
  //! Adds these faces to the fresh part (faces already held are skipped); their triangles are read at commit.
  void add_fresh(std::span<const std::uint32_t> faces);
  //! The triangles of these faces changed; held ones take their current triangle (faces not held are
  //! ignored). Throws as add_block.
  void update(const Mesh& mesh, std::span<const std::uint32_t> faces);
  //! Releases every block whose faces all lie outside `box` (by the block's bounds).
  void drop_outside(const Aabb& box);
  //! Brings the BVHs up to date (refits changed blocks, rebuilds the fresh part if it changed). Queries are
  //! refused (std::logic_error) between a change and commit() plus focus().
  void commit(const Mesh& mesh);
  bool holds(std::uint32_t face) const { return face < holder_.size() && holder_[face] != kNotHeld; }
  //! The segments to test lie in this box: queries visit only the blocks whose bounds meet it. Call after
  //! commit(); until the next change or focus, a segment outside the box may be answered wrongly.
  void focus(const Aabb& box);
  //! As SurfaceQuery::occluded, against the held faces only. Thread-safe between changes.
  bool occluded(const Vec3f& a, const Vec3f& b, float epsilon) const;
  //! For a run of segments in a box smaller than focus()'s (neighbouring rays of a sample): writes to `blocks` the
  //! indices of the focused blocks whose inflated bounds meet `box` (at most focused_blocks() of them, in the order
  //! occluded() visits them) and returns how many. Throws InvalidInput when `blocks` is too small. Thread-safe
  //! between changes.
  std::size_t select(const Aabb& box, std::span<std::uint32_t> blocks) const;
  std::size_t focused_blocks() const { return focused_.size(); }
  //! occluded(a, b, epsilon) for a segment that lies in the box given to select(), visiting only the blocks it
  //! chose: the others miss the box, so occluded() would skip them too and the answer is the same.
  bool occluded(const Vec3f& a, const Vec3f& b, float epsilon, std::span<const std::uint32_t> selected) const;
  //! A batch of segments for occluded_batch(): begin_batch() empties it, add_segment() appends one. Kept
  //! between calls, so a stroke's samples allocate nothing once it has grown.
  void begin_batch();
  void add_segment(const Vec3f& a, const Vec3f& b);
  std::size_t batch_size() const { return batch_.size(); }
  //! blocked[i] = occluded(a_i, b_i, epsilon) for the batch's segments, in the order added. Each block takes
  //! the segments still open that cross its inflated bounds, in packets of 16 rays (rtcOccluded16): Embree's
  //! packet kernel evaluates the same robust triangle test per lane as its single-ray one, so the answers are
  //! occluded()'s (tests LocalOcclusionIndex.BatchEqualsOneRayAtATime*). Not to be called concurrently.
  void occluded_batch(float epsilon, std::span<std::uint8_t> blocked) const;
  //! Faces held.
  std::size_t size() const { return held_; }
  std::size_t block_count() const;
  //! Faces built into a BVH from scratch since the last call (blocks and fresh rebuilds), then resets.
  std::size_t take_built_faces();

 private:
  struct Block;
  static constexpr std::uint32_t kNotHeld = ~std::uint32_t{0};
  static constexpr std::uint32_t kFresh = kNotHeld - 1;
  std::unique_ptr<Block> build_block(const Mesh& mesh, std::span<const std::uint32_t> faces, bool refittable);
  void add_block(std::unique_ptr<Block> block);
  void release_block(std::size_t index);
  void hold(std::uint32_t face, std::uint32_t holder, std::uint32_t primitive);
  // occluded() over the blocks block_at(0), ..., block_at(count - 1).
  template <class BlockAt>
  bool occluded_among(const Vec3f& a, const Vec3f& b, float epsilon, std::size_t count, BlockAt block_at) const;

  struct Segment {
    Vec3f a, b;
  };
  struct OpenRay {
    Vec3f origin, direction, inverse, lo, hi;  // lo, hi: the box of the part tested
    float near, far;
  };
  struct Tracer {  // occluded_batch's scratch for a run of the batch
    std::vector<OpenRay> open;
    std::vector<std::uint32_t> open_of;  // per open ray: its segment
    std::vector<std::uint32_t> crossing;
    std::vector<Aabb> runs;  // per run of consecutive open rays: the box of their boxes
  };
  void trace(std::size_t begin, std::size_t end, float epsilon, std::span<std::uint8_t> blocked) const;
  std::vector<Segment> batch_;
  mutable Tracer tracer_;

  std::vector<std::unique_ptr<Block>> blocks_;  // null slots are free
  std::vector<const Block*> focused_;           // the blocks queries visit (fresh part included)
  bool focused_current_ = false;
  std::unique_ptr<Block> fresh_block_;          // the fresh part's BVH, null when empty
  std::vector<std::uint32_t> fresh_;            // faces of the fresh part
  bool fresh_dirty_ = false;
  bool dirty_ = false;
  std::vector<std::uint32_t> holder_;  // per face: block index, kFresh or kNotHeld
  std::vector<std::uint32_t> prim_;    // per face held by a block: its primitive there
  std::size_t held_ = 0;
  std::size_t built_ = 0;
  float block_size_ = 0;  // 0: one block per add
};

}  // namespace scanpaint::spatial
