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

namespace scanpaint {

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

//! Occlusion tests against a small set of a mesh's triangles, rebuilt for every use: the displacement brush's
//! `visible` test builds one per sample from the faces near the brush (every triangle that could block a
//! segment inside the brush), so that the mesh's SurfaceQuery need not commit the faces each sample changed.
//! Answers exactly as a SurfaceQuery of the whole mesh does for segments whose blockers are all in the set
//! (the same robust ray-triangle test on the same float positions).
class TriangleSetOcclusion {
 public:
  TriangleSetOcclusion();
  ~TriangleSetOcclusion();
  TriangleSetOcclusion(const TriangleSetOcclusion&) = delete;
  TriangleSetOcclusion& operator=(const TriangleSetOcclusion&) = delete;

  //! Replaces the set with these faces of `mesh` at their current positions (copied). Throws InvalidInput for
  //! a face or vertex index out of range or a non-finite corner.
  void assign(const Mesh& mesh, std::span<const std::uint32_t> faces);
  //! As SurfaceQuery::occluded, against the set only. Thread-safe between assigns.
  bool occluded(const Vec3f& a, const Vec3f& b, float epsilon) const;
  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scanpaint
