#include "spatial/surface_query.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <algorithm>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "spatial/triangle_distance.h"

namespace scanpaint::spatial {
namespace {

std::string embree_error_name(RTCError error) {
  switch (error) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "error " + std::to_string(static_cast<int>(error));
}

void throw_if_embree_failed(RTCDevice device, const char* what) {
  const RTCError error = rtcGetDeviceError(device);
  if (error == RTC_ERROR_NONE) return;
  const std::string message = std::string("Embree failed to ") + what + ": " + embree_error_name(error);
  if (error == RTC_ERROR_OUT_OF_MEMORY) throw ResourceLimit(message);
  throw std::runtime_error(message);
}

// One Embree device for the whole process: a device owns a thread pool and its creation costs milliseconds.
std::shared_ptr<RTCDeviceTy> shared_device() {
  static std::mutex mutex;
  static std::weak_ptr<RTCDeviceTy> cached;
  const std::lock_guard lock(mutex);
  if (auto device = cached.lock()) return device;
  RTCDevice raw = rtcNewDevice(nullptr);
  if (!raw) {
    throw std::runtime_error("Embree could not create a device: " + embree_error_name(rtcGetDeviceError(nullptr)));
  }
  std::shared_ptr<RTCDeviceTy> device(raw, [](RTCDevice d) { rtcReleaseDevice(d); });
  cached = device;
  return device;
}

bool finite(const Vec3f& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

void require_finite(const Vec3f& v, const char* what) {
  if (!finite(v)) throw InvalidInput(std::string("SurfaceQuery: ") + what + " is not finite");
}

// The triangles one Embree scene holds: the base (mesh faces by primitive index, some masked) or the overlay
// (its own compact vertex array, primitive i being mesh face face_of[i]).
struct SceneView {
  const float* vertices;  // xyz per vertex, stride 3
  const Triangle* triangles;
  const std::uint8_t* masked = nullptr;     // base: per primitive, nonzero when the overlay serves it
  const std::uint32_t* face_of = nullptr;  // overlay: the mesh face of each primitive
  std::uint32_t face(std::uint32_t prim) const { return face_of ? face_of[prim] : prim; }
  bool skip(std::uint32_t prim) const { return masked && masked[prim]; }
  Vec3f vertex(std::uint32_t i) const { return Eigen::Map<const Vec3f>(vertices + 3 * std::size_t{i}); }
};

struct ClosestPointSearch {
  SceneView view;
  Vec3f query;
  ClosestPoint best;
  bool found = false;
};

bool closest_point_callback(RTCPointQueryFunctionArguments* args) {
  auto* search = static_cast<ClosestPointSearch*>(args->userPtr);
  if (search->view.skip(args->primID)) return false;
  const Triangle& t = search->view.triangles[args->primID];
  const Vec3f a = search->view.vertex(t[0]), b = search->view.vertex(t[1]), c = search->view.vertex(t[2]);
  // Embree hands over every triangle of each leaf near the sphere; most are rejected by two cheap bounds
  // (distance to the triangle's box, to its plane) before the exact, branchy closest-point computation.
  const Vec3f& q = search->query;
  const float radius = args->query->radius;
  const float radius2 = radius * radius;
  const Vec3f below = a.cwiseMin(b).cwiseMin(c) - q;
  const Vec3f above = q - a.cwiseMax(b).cwiseMax(c);
  if (below.cwiseMax(above).cwiseMax(0.0f).squaredNorm() > radius2 * 1.0001f) return false;
  const Vec3f n = (b - a).cross(c - a);
  const float height = n.dot(q - a);
  if (height * height > radius2 * n.squaredNorm() * 1.0001f) return false;
  const TrianglePoint hit = closest_point_on_triangle(q, a, b, c);
  const auto distance = static_cast<float>(std::sqrt(hit.distance_squared));
  if (distance > args->query->radius || (search->found && distance >= search->best.distance)) return false;
  search->found = true;
  search->best.point = hit.point;
  search->best.face = search->view.face(args->primID);
  search->best.u = hit.u;
  search->best.v = hit.v;
  search->best.distance = distance;
  // Shrinking the radius lets Embree cull every node farther than the best triangle so far.
  args->query->radius = distance;
  return true;
}

struct FacesWithinSearch {
  SceneView view;
  Vec3f query;
  float radius;
  std::vector<std::uint32_t>* faces;
  std::vector<float>* distances;
};

bool faces_within_callback(RTCPointQueryFunctionArguments* args) {
  auto* search = static_cast<FacesWithinSearch*>(args->userPtr);
  if (search->view.skip(args->primID)) return false;
  const Triangle& t = search->view.triangles[args->primID];
  const Vec3f a = search->view.vertex(t[0]), b = search->view.vertex(t[1]), c = search->view.vertex(t[2]);
  const Vec3f& q = search->query;
  const float radius2 = search->radius * search->radius;
  const Vec3f below = a.cwiseMin(b).cwiseMin(c) - q;
  const Vec3f above = q - a.cwiseMax(b).cwiseMax(c);
  if (below.cwiseMax(above).cwiseMax(0.0f).squaredNorm() > radius2) return false;
  const double distance2 = closest_point_on_triangle(q, a, b, c).distance_squared;
  if (distance2 <= static_cast<double>(search->radius) * search->radius) {
    search->faces->push_back(search->view.face(args->primID));
    if (search->distances) search->distances->push_back(static_cast<float>(std::sqrt(distance2)));
  }
  return false;  // the radius stays: every triangle inside it is wanted
}

// Rejects hits on masked base faces (the overlay holds their current triangles).
void masked_filter(const RTCFilterFunctionNArguments* args) {
  const auto* masked = static_cast<const std::vector<std::uint8_t>*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const std::uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
    if (prim < masked->size() && (*masked)[prim]) args->valid[i] = 0;
  }
}

RTCRay make_ray(const Vec3f& origin, const Vec3f& unit_direction, float t_min, float t_max) {
  RTCRay ray;
  ray.org_x = origin.x();
  ray.org_y = origin.y();
  ray.org_z = origin.z();
  ray.dir_x = unit_direction.x();
  ray.dir_y = unit_direction.y();
  ray.dir_z = unit_direction.z();
  ray.tnear = t_min;
  ray.tfar = t_max;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}

}  // namespace

struct SurfaceQuery::Impl {
  const Mesh& mesh;
  std::shared_ptr<RTCDeviceTy> device;
  // The base: every face at the last full build, in Embree's own copies (the mesh's arrays may move).
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  float* vertices = nullptr;
  Triangle* triangles = nullptr;
  std::size_t vertex_count = 0;
  std::size_t face_count = 0;
  std::vector<std::uint8_t> masked;  // per base face: served by the overlay (or gone)
  // The overlay: the current triangles of changed, moved and appended faces.
  RTCScene overlay_scene = nullptr;
  RTCGeometry overlay_geometry = nullptr;
  float* overlay_vertices = nullptr;
  Triangle* overlay_triangles = nullptr;
  std::vector<std::uint32_t> overlay_face_of;  // mesh face per overlay primitive
  std::vector<std::uint32_t> listed;            // faces the overlay must serve
  std::vector<std::uint8_t> is_listed;          // per face index
  std::vector<std::uint32_t> local_of;          // scratch: overlay vertex of a mesh vertex
  bool dirty = false;

  explicit Impl(const Mesh& m) : mesh(m), device(shared_device()) {
    // A constructor that throws runs no destructor: give back the Embree objects build() made so far.
    try {
      build();
    } catch (...) {
      release();
      throw;
    }
  }
  ~Impl() { release(); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  SceneView base_view() const { return {vertices, triangles, masked.data(), nullptr}; }
  SceneView overlay_view() const { return {overlay_vertices, overlay_triangles, nullptr, overlay_face_of.data()}; }

  void release_overlay() {
    if (overlay_scene) rtcReleaseScene(overlay_scene);
    if (overlay_geometry) rtcReleaseGeometry(overlay_geometry);
    overlay_scene = nullptr;
    overlay_geometry = nullptr;
    overlay_vertices = nullptr;
    overlay_triangles = nullptr;
    overlay_face_of.clear();
  }

  void release() {
    release_overlay();
    if (scene) rtcReleaseScene(scene);
    if (geometry) rtcReleaseGeometry(geometry);
    scene = nullptr;
    geometry = nullptr;
    vertices = nullptr;
    triangles = nullptr;
  }

  void validate_triangles() const {
    const auto n = static_cast<std::uint32_t>(mesh.positions.size());
    if (mesh.positions.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw InvalidInput("SurfaceQuery: more vertices than 32-bit indices can address");
    }
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      for (const std::uint32_t i : mesh.triangles[f]) {
        if (i >= n) {
          throw InvalidInput("SurfaceQuery: triangle " + std::to_string(f) + " has vertex index " + std::to_string(i) +
                             " out of range (" + std::to_string(n) + " vertices)");
        }
      }
    }
  }

  // Copies positions into Embree's buffer; referenced positions must be finite (unreferenced ones may hold
  // anything, so they are copied as zero and never looked at).
  void copy_positions() {
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
      const Vec3f& p = mesh.positions[i];
      const bool ok = finite(p);
      vertices[3 * i + 0] = ok ? p.x() : 0.0f;
      vertices[3 * i + 1] = ok ? p.y() : 0.0f;
      vertices[3 * i + 2] = ok ? p.z() : 0.0f;
    }
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      for (const std::uint32_t i : mesh.triangles[f]) {
        if (!finite(mesh.positions[i])) {
          throw InvalidInput("SurfaceQuery: vertex " + std::to_string(i) + " of triangle " + std::to_string(f) +
                             " has a non-finite position");
        }
      }
    }
  }

  void build() {
    validate_triangles();
    RTCDevice dev = device.get();
    vertex_count = mesh.positions.size();
    face_count = mesh.triangles.size();
    masked.assign(face_count, 0);
    listed.clear();
    is_listed.assign(face_count, 0);
    dirty = false;
    scene = rtcNewScene(dev);
    throw_if_embree_failed(dev, "create a scene");
    // Robust traversal: a ray through a shared edge or vertex must not slip between triangles, or occlusion
    // tests would leak paint through closed surfaces.
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    if (face_count > 0) {
      geometry = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
      throw_if_embree_failed(dev, "create a triangle geometry");
      vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                             3 * sizeof(float), vertex_count));
      throw_if_embree_failed(dev, "allocate the vertex buffer");
      copy_positions();
      triangles = static_cast<Triangle*>(
          rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, sizeof(Triangle), face_count));
      throw_if_embree_failed(dev, "allocate the index buffer");
      std::copy(mesh.triangles.begin(), mesh.triangles.end(), triangles);
      rtcSetGeometryUserData(geometry, &masked);
      rtcSetGeometryIntersectFilterFunction(geometry, masked_filter);
      rtcSetGeometryOccludedFilterFunction(geometry, masked_filter);
      rtcCommitGeometry(geometry);
      rtcAttachGeometry(scene, geometry);
      throw_if_embree_failed(dev, "set up the triangle geometry");
    }
    rtcCommitScene(scene);
    throw_if_embree_failed(dev, "build the BVH");
  }

  void rebuild() {
    release();
    build();
  }

  void refit() {
    if (mesh.positions.size() != vertex_count || mesh.triangles.size() != face_count || !listed.empty() ||
        std::any_of(masked.begin(), masked.end(), [](std::uint8_t m) { return m != 0; })) {
      rebuild();  // the faces changed since the build: a refit would keep stale triangles
      return;
    }
    if (face_count == 0) return;
    copy_positions();
    rtcUpdateGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(geometry);
    rtcCommitScene(scene);
    throw_if_embree_failed(device.get(), "refit the BVH");
  }

  void update_faces(std::span<const std::uint32_t> faces) {
    for (const std::uint32_t f : faces) {
      if (f >= is_listed.size()) is_listed.resize(std::max<std::size_t>(f + 1, 2 * is_listed.size()), 0);
      if (f < face_count) masked[f] = 1;
      if (!is_listed[f]) {
        is_listed[f] = 1;
        listed.push_back(f);
      }
    }
    if (!faces.empty()) dirty = true;
  }

  void commit() {
    if (!dirty) return;
    dirty = false;
    // Faces no longer in the mesh leave the overlay (masked, if they were base faces, until the next build).
    std::size_t kept = 0;
    for (const std::uint32_t f : listed) {
      if (f < mesh.face_count()) {
        listed[kept++] = f;
      } else {
        is_listed[f] = 0;
      }
    }
    listed.resize(kept);
    // A large overlay slows every query and its rebuild: fold it into a new base.
    if (listed.size() > std::max<std::size_t>(kOverlayMinimum, face_count / kOverlayFraction)) {
      rebuild();
      return;
    }
    release_overlay();
    if (listed.empty()) return;
    RTCDevice dev = device.get();
    const std::size_t n = mesh.vertex_count();
    if (local_of.size() < n) local_of.resize(n, kNoVertex);
    std::vector<std::uint32_t> used;
    used.reserve(listed.size());
    std::vector<Triangle> local(listed.size());
    for (std::size_t i = 0; i < listed.size(); ++i) {
      const Triangle& t = mesh.triangles[listed[i]];
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = t[k];
        SCANPAINT_CHECK(v < n, "SurfaceQuery: an updated triangle names a missing vertex");
        if (local_of[v] == kNoVertex) {
          local_of[v] = static_cast<std::uint32_t>(used.size());
          used.push_back(v);
        }
        local[i][k] = local_of[v];
      }
    }
    overlay_scene = rtcNewScene(dev);
    rtcSetSceneFlags(overlay_scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(overlay_scene, RTC_BUILD_QUALITY_LOW);
    overlay_geometry = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    throw_if_embree_failed(dev, "create the overlay geometry");
    overlay_vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        overlay_geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), used.size()));
    overlay_triangles = static_cast<Triangle*>(rtcSetNewGeometryBuffer(
        overlay_geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, sizeof(Triangle), local.size()));
    throw_if_embree_failed(dev, "allocate the overlay buffers");
    for (std::size_t i = 0; i < used.size(); ++i) {
      const Vec3f& p = mesh.positions[used[i]];
      if (!finite(p))
        throw InvalidInput("SurfaceQuery: vertex " + std::to_string(used[i]) + " has a non-finite position");
      overlay_vertices[3 * i + 0] = p.x();
      overlay_vertices[3 * i + 1] = p.y();
      overlay_vertices[3 * i + 2] = p.z();
      local_of[used[i]] = kNoVertex;
    }
    std::copy(local.begin(), local.end(), overlay_triangles);
    overlay_face_of = listed;
    rtcCommitGeometry(overlay_geometry);
    rtcAttachGeometry(overlay_scene, overlay_geometry);
    rtcCommitScene(overlay_scene);
    throw_if_embree_failed(dev, "build the overlay BVH");
  }

  static constexpr std::uint32_t kNoVertex = ~std::uint32_t{0};
  static constexpr std::size_t kOverlayMinimum = 1 << 16;
  static constexpr std::size_t kOverlayFraction = 8;

  bool empty() const { return face_count == 0 && overlay_face_of.empty(); }

  bool blocked(const Vec3f& origin, const Vec3f& unit_direction, float near, float far) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray = make_ray(origin, unit_direction, near, far);
    rtcOccluded1(scene, &context, &ray);
    if (ray.tfar < 0.0f) return true;  // Embree sets tfar to -inf on a hit
    if (!overlay_scene) return false;
    ray = make_ray(origin, unit_direction, near, far);
    rtcInitIntersectContext(&context);
    rtcOccluded1(overlay_scene, &context, &ray);
    return ray.tfar < 0.0f;
  }

  void require_current() const {
    SCANPAINT_CHECK(!dirty, "SurfaceQuery: faces were updated but not committed");
  }
};

SurfaceQuery::SurfaceQuery(const Mesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}
SurfaceQuery::~SurfaceQuery() = default;

namespace {

RTCPointQuery make_point_query(const Vec3f& p, float radius) {
  RTCPointQuery query;
  query.x = p.x();
  query.y = p.y();
  query.z = p.z();
  query.time = 0.0f;
  query.radius = radius;
  return query;
}

}  // namespace

std::optional<ClosestPoint> SurfaceQuery::closest_point(const Vec3f& p, float max_distance) const {
  require_finite(p, "closest-point query point");
  if (std::isnan(max_distance)) throw InvalidInput("SurfaceQuery: closest-point max_distance is NaN");
  impl_->require_current();
  if (impl_->empty() || max_distance < 0) return std::nullopt;
  ClosestPointSearch search{impl_->base_view(), p, {}, false};
  RTCPointQuery query = make_point_query(p, max_distance);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, closest_point_callback, &search);
  if (impl_->overlay_scene) {
    search.view = impl_->overlay_view();
    query = make_point_query(p, search.found ? search.best.distance : max_distance);
    rtcInitPointQueryContext(&context);
    rtcPointQuery(impl_->overlay_scene, &query, &context, closest_point_callback, &search);
  }
  if (!search.found) return std::nullopt;
  return search.best;
}

void SurfaceQuery::faces_within(const Vec3f& p, float radius, std::vector<std::uint32_t>& faces,
                                std::vector<float>* distances) const {
  require_finite(p, "faces_within query point");
  if (std::isnan(radius)) throw InvalidInput("SurfaceQuery: faces_within radius is NaN");
  impl_->require_current();
  if (impl_->empty() || radius < 0) return;
  FacesWithinSearch search{impl_->base_view(), p, radius, &faces, distances};
  RTCPointQuery query = make_point_query(p, radius);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, faces_within_callback, &search);
  if (impl_->overlay_scene) {
    search.view = impl_->overlay_view();
    query = make_point_query(p, radius);
    rtcInitPointQueryContext(&context);
    rtcPointQuery(impl_->overlay_scene, &query, &context, faces_within_callback, &search);
  }
}

std::optional<RayHit> SurfaceQuery::intersect(const Vec3f& origin, const Vec3f& direction, float t_min,
                                              float t_max) const {
  require_finite(origin, "ray origin");
  require_finite(direction, "ray direction");
  const float length = direction.norm();
  if (!(length > 0.0f)) throw InvalidInput("SurfaceQuery: ray direction is zero");
  if (!(t_min >= 0.0f)) throw InvalidInput("SurfaceQuery: ray t_min must be >= 0 (and not NaN)");
  if (std::isnan(t_max)) throw InvalidInput("SurfaceQuery: ray t_max is NaN");
  impl_->require_current();
  if (impl_->empty() || t_min > t_max) return std::nullopt;

  const auto trace = [&](RTCScene scene, float far, RTCRayHit& rayhit) {
    rayhit.ray = make_ray(origin, direction / length, t_min, far);
    rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rayhit.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect1(scene, &context, &rayhit);
    return rayhit.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  };
  RTCRayHit rayhit;
  std::optional<SceneView> view;
  RTCRayHit best;
  if (trace(impl_->scene, t_max, rayhit)) {
    best = rayhit;
    view = impl_->base_view();
  }
  if (impl_->overlay_scene && trace(impl_->overlay_scene, view ? best.ray.tfar : t_max, rayhit)) {
    best = rayhit;
    view = impl_->overlay_view();
  }
  if (!view) return std::nullopt;

  RayHit hit;
  hit.t = best.ray.tfar;
  hit.face = view->face(best.hit.primID);
  hit.u = best.hit.u;
  hit.v = best.hit.v;
  // The point from the barycentrics lies on the triangle itself, not a rounding step off it.
  const Triangle& t = view->triangles[best.hit.primID];
  hit.point = (1.0f - hit.u - hit.v) * view->vertex(t[0]) + hit.u * view->vertex(t[1]) + hit.v * view->vertex(t[2]);
  return hit;
}

bool SurfaceQuery::occluded(const Vec3f& a, const Vec3f& b, float epsilon) const {
  require_finite(a, "occlusion segment start");
  require_finite(b, "occlusion segment end");
  if (!(epsilon >= 0.0f)) throw InvalidInput("SurfaceQuery: occlusion epsilon must be >= 0 (and not NaN)");
  impl_->require_current();
  const Vec3f d = b - a;
  const float length = d.norm();
  if (impl_->empty() || length <= 2.0f * epsilon) return false;
  return impl_->blocked(a, d / length, epsilon, length - epsilon);
}

void SurfaceQuery::occluded_many(const Vec3f& from, std::span<const Vec3f> targets, float epsilon,
                                 std::span<std::uint8_t> blocked) const {
  require_finite(from, "occlusion origin");
  if (!(epsilon >= 0.0f)) throw InvalidInput("SurfaceQuery: occlusion epsilon must be >= 0 (and not NaN)");
  if (blocked.size() != targets.size()) {
    throw InvalidInput("SurfaceQuery: occluded_many needs one output per target (" + std::to_string(targets.size()) +
                       " targets, " + std::to_string(blocked.size()) + " outputs)");
  }
  impl_->require_current();
  if (impl_->empty()) {
    std::fill(blocked.begin(), blocked.end(), std::uint8_t{0});
    return;
  }
  // One ray at a time: measured faster here than Embree's 16-wide packets (12.6 ms) and its ray streams
  // (14.1 ms) for the 35,947 vertices of the bunny seen from one point (8.2 ms), because rays to vertices
  // in index order diverge too much to share a traversal. Large batches are split across threads.
  const auto trace = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      require_finite(targets[i], "occlusion target");
      const Vec3f d = targets[i] - from;
      const float length = d.norm();
      blocked[i] = 0;
      if (length <= 2.0f * epsilon) continue;
      blocked[i] = impl_->blocked(from, d / length, epsilon, length - epsilon) ? 1 : 0;
    }
  };
  constexpr std::size_t kParallelChunk = 1024;
  if (targets.size() >= 4 * kParallelChunk) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, targets.size(), kParallelChunk),
                      [&](const tbb::blocked_range<std::size_t>& r) { trace(r.begin(), r.end()); });
  } else {
    trace(0, targets.size());
  }
}

namespace {

// The local index's blocks live on the process's default Embree device (SurfaceQuery's), kept for the process.
// Not on a device of their own made with "threads=1": with Embree's TBB tasking such a device sets a process-wide
// tbb::global_control of one thread whenever no other device is alive, so once a canvas with visible displacement
// was gone every parallel loop of the program ran on one thread (test LocalOcclusionIndex.LeavesTheProcessParallelismAlone).
// Either way Embree commits a scene inside its device's own task arena, which held both threads in the canvas
// (its SurfaceQuery's default device came first), so the blocks' builds and refits are as before.
RTCDevice local_occlusion_device() {
  static const std::shared_ptr<RTCDeviceTy> device = shared_device();
  return device.get();
}

}  // namespace

// One Embree BVH of held faces. Primitive i is mesh face face_of[i] with corners 3i, 3i + 1, 3i + 2 of its own
// vertex buffer. A refittable block lives in a dynamic scene whose one geometry is refitted when corners
// move; the fresh part is rebuilt instead.
struct LocalOcclusionIndex::Block {
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  float* corners = nullptr;
  std::vector<std::uint32_t> face_of;
  Aabb bounds;       // holds every corner written so far (exact after a commit)
  Aabb reach;        // bounds inflated so that a segment missing it cannot be blocked by the block
  bool dirty = false;

  Block() = default;
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;
  ~Block() {
    if (scene) rtcReleaseScene(scene);
    if (geometry) rtcReleaseGeometry(geometry);
  }
  // Corners of face f of the mesh into primitive i; false if one is not finite.
  bool write(const Mesh& mesh, std::size_t i, std::uint32_t f) {
    const Triangle& t = mesh.triangles[f];
    float* out = corners + 9 * i;
    for (int k = 0; k < 3; ++k) {
      const Vec3f& p = mesh.positions[t[k]];
      if (!finite(p)) return false;
      out[3 * k + 0] = p.x();
      out[3 * k + 1] = p.y();
      out[3 * k + 2] = p.z();
      bounds.extend(p);
    }
    return true;
  }
  void settle() {
    RTCBounds b;
    rtcGetSceneBounds(scene, &b);
    bounds.min = Vec3f(b.lower_x, b.lower_y, b.lower_z);
    bounds.max = Vec3f(b.upper_x, b.upper_y, b.upper_z);
    // Embree's robust test accepts a hit a few ulps outside a triangle, at a distance computed with a
    // reciprocal: far less than this margin, relative to the block's size and its distance from the origin.
    const Vec3f magnitude = bounds.min.cwiseAbs().cwiseMax(bounds.max.cwiseAbs());
    const float margin = 1e-4f * bounds.diagonal() + 1e-5f * magnitude.maxCoeff() + 1e-30f;
    reach.min = bounds.min - Vec3f::Constant(margin);
    reach.max = bounds.max + Vec3f::Constant(margin);
  }
};

LocalOcclusionIndex::LocalOcclusionIndex() = default;
LocalOcclusionIndex::~LocalOcclusionIndex() = default;

std::size_t LocalOcclusionIndex::block_count() const {
  return static_cast<std::size_t>(
      std::count_if(blocks_.begin(), blocks_.end(), [](const std::unique_ptr<Block>& b) { return b != nullptr; }));
}

std::size_t LocalOcclusionIndex::take_built_faces() { return std::exchange(built_, 0); }

void LocalOcclusionIndex::hold(std::uint32_t face, std::uint32_t holder, std::uint32_t primitive) {
  if (face >= holder_.size()) {
    const std::size_t size = std::max<std::size_t>(face + std::size_t{1}, 2 * holder_.size());
    holder_.resize(size, kNotHeld);
    prim_.resize(size, 0);
  }
  if (holder_[face] == kNotHeld && holder != kNotHeld) ++held_;
  if (holder_[face] != kNotHeld && holder == kNotHeld) --held_;
  holder_[face] = holder;
  prim_[face] = primitive;
}

void LocalOcclusionIndex::clear() {
  focused_.clear();
  focused_current_ = false;
  for (std::size_t i = 0; i < blocks_.size(); ++i) release_block(i);
  blocks_.clear();
  for (const std::uint32_t f : fresh_) hold(f, kNotHeld, 0);
  fresh_.clear();
  fresh_block_.reset();
  fresh_dirty_ = dirty_ = false;
}

void LocalOcclusionIndex::release_block(std::size_t index) {
  if (!blocks_[index]) return;
  focused_current_ = false;
  for (const std::uint32_t f : blocks_[index]->face_of) hold(f, kNotHeld, 0);
  blocks_[index].reset();
}

std::unique_ptr<LocalOcclusionIndex::Block> LocalOcclusionIndex::build_block(const Mesh& mesh,
                                                                              std::span<const std::uint32_t> faces,
                                                                              bool refittable) {
  const std::size_t n = mesh.vertex_count();
  for (const std::uint32_t f : faces) {
    if (f >= mesh.face_count())
      throw InvalidInput("LocalOcclusionIndex: face " + std::to_string(f) + " is out of range");
    for (const std::uint32_t v : mesh.triangles[f])
      if (v >= n) throw InvalidInput("LocalOcclusionIndex: face " + std::to_string(f) + " names a missing vertex");
  }
  RTCDevice dev = local_occlusion_device();
  auto block = std::make_unique<Block>();
  block->face_of.assign(faces.begin(), faces.end());
  block->geometry = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  throw_if_embree_failed(dev, "create a local occlusion geometry");
  block->corners = static_cast<float*>(rtcSetNewGeometryBuffer(block->geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * faces.size()));
  auto* triangles = static_cast<Triangle*>(rtcSetNewGeometryBuffer(block->geometry, RTC_BUFFER_TYPE_INDEX, 0,
                                                                   RTC_FORMAT_UINT3, sizeof(Triangle), faces.size()));
  if (rtcGetDeviceError(dev) != RTC_ERROR_NONE || !block->corners || !triangles)
    throw ResourceLimit("Embree could not allocate a local occlusion block of " + std::to_string(faces.size()) +
                        " faces");
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (!block->write(mesh, i, faces[i]))
      throw InvalidInput("LocalOcclusionIndex: face " + std::to_string(faces[i]) + " has a non-finite corner");
    const auto c = static_cast<std::uint32_t>(3 * i);
    triangles[i] = Triangle{c, c + 1, c + 2};
  }
  if (refittable) rtcSetGeometryBuildQuality(block->geometry, RTC_BUILD_QUALITY_REFIT);
  rtcCommitGeometry(block->geometry);
  block->scene = rtcNewScene(dev);
  // Robust as the mesh's own index: a ray through a shared edge must not slip between triangles. A low-quality
  // scene is a two-level one, whose geometry BVH a commit refits when only corners moved.
  rtcSetSceneFlags(block->scene, refittable ? RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_DYNAMIC : RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(block->scene, RTC_BUILD_QUALITY_LOW);
  rtcAttachGeometry(block->scene, block->geometry);
  rtcCommitScene(block->scene);
  throw_if_embree_failed(dev, "build a local occlusion BVH");
  block->settle();
  built_ += faces.size();
  return block;
}

void LocalOcclusionIndex::set_block_size(float size) {
  if (!(size > 0.0f) || !std::isfinite(size))
    throw InvalidInput("LocalOcclusionIndex: block size must be positive and finite, got " + std::to_string(size));
  block_size_ = size;
}

void LocalOcclusionIndex::add_block(std::unique_ptr<Block> block) {
  std::size_t slot = 0;
  while (slot < blocks_.size() && blocks_[slot]) ++slot;
  if (slot == blocks_.size()) blocks_.emplace_back();
  for (std::size_t i = 0; i < block->face_of.size(); ++i)
    hold(block->face_of[i], static_cast<std::uint32_t>(slot), static_cast<std::uint32_t>(i));
  blocks_[slot] = std::move(block);
  focused_current_ = false;
}

void LocalOcclusionIndex::add_blocks(const Mesh& mesh, std::span<const std::uint32_t> faces) {
  // Each new face with the grid cube of its centroid (checked first: an index out of range throws here).
  struct Binned {
    std::uint64_t cube;
    std::uint32_t face;
  };
  std::vector<Binned> binned;
  binned.reserve(faces.size());
  const std::size_t n = mesh.vertex_count();
  for (const std::uint32_t f : faces) {
    if (holds(f)) continue;
    if (f >= mesh.face_count())
      throw InvalidInput("LocalOcclusionIndex: face " + std::to_string(f) + " is out of range");
    const Triangle& t = mesh.triangles[f];
    for (const std::uint32_t v : t)
      if (v >= n) throw InvalidInput("LocalOcclusionIndex: face " + std::to_string(f) + " names a missing vertex");
    std::uint64_t cube = 0;
    if (block_size_ > 0.0f) {
      const Vec3f centroid = (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0f;
      for (int k = 0; k < 3; ++k) {
        // 21 bits a coordinate; cubes farther out share a key (only compactness suffers, never the answers).
        const float c = std::clamp(std::floor(centroid[k] / block_size_), -1048576.0f, 1048575.0f);
        const auto key = static_cast<std::uint64_t>(static_cast<std::int64_t>(std::isfinite(c) ? c : 0.0f) + 1048576);
        cube |= key << (21 * k);
      }
    }
    binned.push_back({cube, f});
  }
  std::sort(binned.begin(), binned.end(), [](const Binned& x, const Binned& y) {
    return x.cube != y.cube ? x.cube < y.cube : x.face < y.face;
  });
  // A face listed twice is held once.
  binned.erase(std::unique(binned.begin(), binned.end(),
                           [](const Binned& x, const Binned& y) { return x.face == y.face && x.cube == y.cube; }),
               binned.end());
  // Build every block before holding any, so that a throw leaves the index as it was.
  std::vector<std::unique_ptr<Block>> built;
  std::vector<std::uint32_t> run;
  for (std::size_t i = 0; i < binned.size();) {
    std::size_t j = i;
    run.clear();
    while (j < binned.size() && binned[j].cube == binned[i].cube) run.push_back(binned[j++].face);
    built.push_back(build_block(mesh, run, /*refittable=*/true));
    i = j;
  }
  for (std::unique_ptr<Block>& block : built) add_block(std::move(block));
}

void LocalOcclusionIndex::add_fresh(std::span<const std::uint32_t> faces) {
  for (const std::uint32_t f : faces) {
    if (holds(f)) continue;
    hold(f, kFresh, static_cast<std::uint32_t>(fresh_.size()));
    fresh_.push_back(f);
    fresh_dirty_ = dirty_ = true;
  }
}

void LocalOcclusionIndex::update(const Mesh& mesh, std::span<const std::uint32_t> faces) {
  for (const std::uint32_t f : faces) {
    if (!holds(f)) continue;
    if (f >= mesh.face_count())
      throw InvalidInput("LocalOcclusionIndex: held face " + std::to_string(f) + " is no longer in the mesh");
    if (holder_[f] == kFresh) {
      fresh_dirty_ = dirty_ = true;
      continue;
    }
    for (const std::uint32_t v : mesh.triangles[f])
      if (v >= mesh.vertex_count())
        throw InvalidInput("LocalOcclusionIndex: face " + std::to_string(f) + " names a missing vertex");
    Block& block = *blocks_[holder_[f]];
    if (!block.write(mesh, prim_[f], f))
      throw InvalidInput("LocalOcclusionIndex: face " + std::to_string(f) + " has a non-finite corner");
    block.dirty = dirty_ = true;
  }
}

void LocalOcclusionIndex::drop_outside(const Aabb& box) {
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    if (!blocks_[i]) continue;
    const Aabb& b = blocks_[i]->bounds;
    if ((b.min.array() > box.max.array()).any() || (b.max.array() < box.min.array()).any()) release_block(i);
  }
}

void LocalOcclusionIndex::commit(const Mesh& mesh) {
  if (!dirty_) return;
  focused_current_ = false;
  // A fresh part this large costs more to rebuild than a block costs to build once: it becomes one.
  constexpr std::size_t kFreshFold = 512;
  if (fresh_.size() >= kFreshFold) {
    std::vector<std::uint32_t> faces = std::move(fresh_);
    fresh_.clear();
    for (const std::uint32_t f : faces) hold(f, kNotHeld, 0);
    fresh_block_.reset();
    fresh_dirty_ = false;
    add_blocks(mesh, faces);
  }
  for (const std::unique_ptr<Block>& block : blocks_) {
    if (!block || !block->dirty) continue;
    rtcUpdateGeometryBuffer(block->geometry, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(block->geometry);
    rtcCommitScene(block->scene);
    throw_if_embree_failed(local_occlusion_device(), "refit a local occlusion BVH");
    block->settle();
    block->dirty = false;
  }
  if (fresh_dirty_) {
    fresh_block_.reset();
    if (!fresh_.empty()) fresh_block_ = build_block(mesh, fresh_, /*refittable=*/false);
    fresh_dirty_ = false;
  }
  dirty_ = false;
}

namespace {

// Whether the part [near, far] of the ray origin + t * direction (its box lo, hi) may meet a block whose inflated
// bounds are `reach`: the parameter range inside them, per axis (slabs); an axis the direction hardly moves along
// is left to the box test. The margin of the bounds covers the rounding.
bool ray_may_meet(const Aabb& reach, const Vec3f& origin, const Vec3f& direction, const Vec3f& inverse, float near,
                  float far, const Vec3f& lo, const Vec3f& hi) {
  if ((lo.array() > reach.max.array()).any() || (hi.array() < reach.min.array()).any()) return false;
  float enter = near, leave = far;
  for (int k = 0; k < 3; ++k) {
    if (!(std::abs(direction[k]) > 1e-6f)) continue;
    float t0 = (reach.min[k] - origin[k]) * inverse[k], t1 = (reach.max[k] - origin[k]) * inverse[k];
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    leave = std::min(leave, t1);
  }
  return !(enter - leave > 1e-5f * (std::abs(enter) + std::abs(leave)) + 1e-30f);
}

}  // namespace

template <class BlockAt>
bool LocalOcclusionIndex::occluded_among(const Vec3f& a, const Vec3f& b, float epsilon, std::size_t count,
                                         BlockAt block_at) const {
  require_finite(a, "occlusion segment start");
  require_finite(b, "occlusion segment end");
  if (!(epsilon >= 0.0f)) throw InvalidInput("LocalOcclusionIndex: occlusion epsilon must be >= 0 (and not NaN)");
  SCANPAINT_CHECK(!dirty_ && focused_current_, "LocalOcclusionIndex: queried before commit() and focus()");
  const Vec3f d = b - a;
  const float length = d.norm();
  if (length <= 2.0f * epsilon) return false;
  const Vec3f direction = d / length;
  const float near = epsilon, far = length - epsilon;
  const Vec3f p = a + near * direction, q = a + far * direction;
  const Vec3f lo = p.cwiseMin(q), hi = p.cwiseMax(q);
  const Vec3f inverse = direction.cwiseInverse();
  for (std::size_t i = 0; i < count; ++i) {
    const Block* block = block_at(i);
    if (!ray_may_meet(block->reach, a, direction, inverse, near, far, lo, hi)) continue;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray = make_ray(a, direction, epsilon, length - epsilon);
    rtcOccluded1(block->scene, &context, &ray);
    if (ray.tfar < 0.0f) return true;
  }
  return false;
}

bool LocalOcclusionIndex::occluded(const Vec3f& a, const Vec3f& b, float epsilon) const {
  return occluded_among(a, b, epsilon, focused_.size(), [&](std::size_t i) { return focused_[i]; });
}

bool LocalOcclusionIndex::occluded(const Vec3f& a, const Vec3f& b, float epsilon,
                                   std::span<const std::uint32_t> selected) const {
  for (const std::uint32_t i : selected)
    if (i >= focused_.size()) throw InvalidInput("LocalOcclusionIndex: a selected block is not focused");
  return occluded_among(a, b, epsilon, selected.size(), [&](std::size_t i) { return focused_[selected[i]]; });
}

std::size_t LocalOcclusionIndex::select(const Aabb& box, std::span<std::uint32_t> blocks) const {
  SCANPAINT_CHECK(!dirty_ && focused_current_, "LocalOcclusionIndex: queried before commit() and focus()");
  std::size_t count = 0;
  for (std::size_t i = 0; i < focused_.size(); ++i) {
    const Aabb& reach = focused_[i]->reach;
    if ((reach.min.array() > box.max.array()).any() || (reach.max.array() < box.min.array()).any()) continue;
    if (count == blocks.size())
      throw InvalidInput("LocalOcclusionIndex: select needs room for " + std::to_string(focused_.size()) + " blocks");
    blocks[count++] = static_cast<std::uint32_t>(i);
  }
  return count;
}

void LocalOcclusionIndex::begin_batch() { batch_.clear(); }

void LocalOcclusionIndex::add_segment(const Vec3f& a, const Vec3f& b) { batch_.push_back({a, b}); }

void LocalOcclusionIndex::occluded_batch(float epsilon, std::span<std::uint8_t> blocked) const {
  if (blocked.size() != batch_.size()) {
    throw InvalidInput("LocalOcclusionIndex: occluded_batch needs one output per segment (" +
                       std::to_string(batch_.size()) + " segments, " + std::to_string(blocked.size()) + " outputs)");
  }
  if (!(epsilon >= 0.0f)) throw InvalidInput("LocalOcclusionIndex: occlusion epsilon must be >= 0 (and not NaN)");
  SCANPAINT_CHECK(!dirty_ && focused_current_, "LocalOcclusionIndex: queried before commit() and focus()");
  for (const Segment& s : batch_) {
    require_finite(s.a, "occlusion segment start");
    require_finite(s.b, "occlusion segment end");
  }
  trace(0, batch_.size(), epsilon, blocked);
}

void LocalOcclusionIndex::trace(std::size_t begin, std::size_t end, float epsilon,
                                std::span<std::uint8_t> blocked) const {
  Tracer& tracer = tracer_;
  // The rays as occluded() makes them, one per segment longer than both ends' epsilon.
  std::vector<OpenRay>& open = tracer.open;
  std::vector<std::uint32_t>& open_of = tracer.open_of;
  std::vector<std::uint32_t>& crossing = tracer.crossing;
  open.clear();
  open_of.clear();
  for (std::size_t i = begin; i < end; ++i) {
    const Vec3f& a = batch_[i].a;
    blocked[i] = 0;
    const Vec3f d = batch_[i].b - a;
    const float length = d.norm();
    if (length <= 2.0f * epsilon) continue;
    const Vec3f direction = d / length;
    const float near = epsilon, far = length - epsilon;
    const Vec3f p = a + near * direction, q = a + far * direction;
    open.push_back({a, direction, direction.cwiseInverse(), p.cwiseMin(q), p.cwiseMax(q), near, far});
    open_of.push_back(static_cast<std::uint32_t>(i));
  }
  constexpr std::size_t kPacket = 16;
  alignas(64) int valid[kPacket];
  RTCRay16 packet;
  RTCIntersectContext context;
  // Runs of consecutive rays (neighbours in the batch, so near each other) with the box of their boxes: a block
  // that misses a run's box misses every ray of it.
  constexpr std::size_t kRun = 32;
  std::vector<Aabb>& runs = tracer.runs;
  const auto box_runs = [&] {
    runs.clear();
    for (std::size_t start = 0; start < open.size(); start += kRun) {
      Aabb box;
      for (std::size_t j = start; j < std::min(open.size(), start + kRun); ++j) {
        box.extend(open[j].lo);
        box.extend(open[j].hi);
      }
      runs.push_back(box);
    }
  };
  box_runs();
  for (const Block* block : focused_) {
    if (open.empty()) break;
    crossing.clear();
    const Aabb& reach = block->reach;
    for (std::size_t run = 0; run < runs.size(); ++run) {
      if ((runs[run].min.array() > reach.max.array()).any() || (runs[run].max.array() < reach.min.array()).any())
        continue;
      for (std::size_t j = run * kRun; j < std::min(open.size(), (run + 1) * kRun); ++j) {
        const OpenRay& r = open[j];
        if (ray_may_meet(reach, r.origin, r.direction, r.inverse, r.near, r.far, r.lo, r.hi))
          crossing.push_back(static_cast<std::uint32_t>(j));
      }
    }
    bool any = false;
    for (std::size_t start = 0; start < crossing.size(); start += kPacket) {
      const std::size_t count = std::min(kPacket, crossing.size() - start);
      for (std::size_t lane = 0; lane < kPacket; ++lane) {
        const bool used = lane < count;
        valid[lane] = used ? -1 : 0;
        // Unused lanes get a copy of the packet's first ray (valid 0: Embree ignores them).
        const OpenRay& r = open[crossing[start + (used ? lane : 0)]];
        packet.org_x[lane] = r.origin.x();
        packet.org_y[lane] = r.origin.y();
        packet.org_z[lane] = r.origin.z();
        packet.dir_x[lane] = r.direction.x();
        packet.dir_y[lane] = r.direction.y();
        packet.dir_z[lane] = r.direction.z();
        packet.tnear[lane] = r.near;
        packet.tfar[lane] = r.far;
        packet.time[lane] = 0.0f;
        packet.mask[lane] = 0xFFFFFFFFu;
        packet.id[lane] = 0;
        packet.flags[lane] = 0;
      }
      rtcInitIntersectContext(&context);
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      rtcOccluded16(valid, block->scene, &context, &packet);
      for (std::size_t lane = 0; lane < count; ++lane) {
        if (!(packet.tfar[lane] < 0.0f)) continue;  // Embree sets tfar to -inf on a hit
        blocked[open_of[crossing[start + lane]]] = 1;
        any = true;
      }
    }
    if (!any) continue;
    // Blocked rays need no other block.
    std::size_t kept = 0;
    for (std::size_t j = 0; j < open.size(); ++j) {
      if (blocked[open_of[j]]) continue;
      open[kept] = open[j];
      open_of[kept] = open_of[j];
      ++kept;
    }
    open.resize(kept);
    open_of.resize(kept);
    box_runs();
  }
}

void LocalOcclusionIndex::focus(const Aabb& box) {
  SCANPAINT_CHECK(!dirty_, "LocalOcclusionIndex: faces changed but were not committed");
  focused_.clear();
  const auto meets = [&](const Block& b) {
    return !((b.reach.min.array() > box.max.array()).any() || (b.reach.max.array() < box.min.array()).any());
  };
  for (const std::unique_ptr<Block>& block : blocks_)
    if (block && meets(*block)) focused_.push_back(block.get());
  if (fresh_block_ && meets(*fresh_block_)) focused_.push_back(fresh_block_.get());
  focused_current_ = true;
}

void SurfaceQuery::update_faces(std::span<const std::uint32_t> faces) { impl_->update_faces(faces); }
void SurfaceQuery::commit() { impl_->commit(); }
bool SurfaceQuery::needs_commit() const { return impl_->dirty; }
std::size_t SurfaceQuery::overlay_faces() const { return impl_->listed.size(); }

void SurfaceQuery::refit() { impl_->refit(); }
void SurfaceQuery::rebuild() { impl_->rebuild(); }

}  // namespace scanpaint::spatial
