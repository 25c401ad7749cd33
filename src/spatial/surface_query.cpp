#include "spatial/surface_query.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <algorithm>
#include <mutex>
#include <string>
#include <vector>

#include "core/errors.h"
#include "spatial/triangle_distance.h"

namespace scanpaint {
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

// Triangle sets are small and rebuilt every use: one build thread, so no parallel start-up per build.
std::shared_ptr<RTCDeviceTy> small_build_device() {
  static std::mutex mutex;
  static std::weak_ptr<RTCDeviceTy> cached;
  const std::lock_guard lock(mutex);
  if (auto device = cached.lock()) return device;
  RTCDevice raw = rtcNewDevice("threads=1");
  if (!raw) {
    throw std::runtime_error("Embree could not create a device: " + embree_error_name(rtcGetDeviceError(nullptr)));
  }
  std::shared_ptr<RTCDeviceTy> device(raw, [](RTCDevice d) { rtcReleaseDevice(d); });
  cached = device;
  return device;
}

struct TriangleSetOcclusion::Impl {
  std::shared_ptr<RTCDeviceTy> device = small_build_device();
  RTCScene scene = nullptr;
  std::size_t faces = 0;
  std::vector<std::uint32_t> local_of;  // per mesh vertex: its index in the set's vertex buffer, or kNone
  std::vector<std::uint32_t> used;
  static constexpr std::uint32_t kNone = ~std::uint32_t{0};

  ~Impl() { release(); }
  void release() {
    if (scene) rtcReleaseScene(scene);
    scene = nullptr;
    faces = 0;
  }
};

TriangleSetOcclusion::TriangleSetOcclusion() : impl_(std::make_unique<Impl>()) {}
TriangleSetOcclusion::~TriangleSetOcclusion() = default;
std::size_t TriangleSetOcclusion::size() const { return impl_->faces; }

void TriangleSetOcclusion::assign(const Mesh& mesh, std::span<const std::uint32_t> faces) {
  Impl& m = *impl_;
  m.release();
  if (faces.empty()) return;
  const std::size_t n = mesh.vertex_count();
  if (m.local_of.size() < n) m.local_of.resize(n, Impl::kNone);
  m.used.clear();
  std::vector<Triangle> local(faces.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (faces[i] >= mesh.face_count())
      throw InvalidInput("TriangleSetOcclusion: face " + std::to_string(faces[i]) + " is out of range");
    const Triangle& t = mesh.triangles[faces[i]];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = t[k];
      if (v >= n) {
        for (const std::uint32_t u : m.used) m.local_of[u] = Impl::kNone;
        throw InvalidInput("TriangleSetOcclusion: face " + std::to_string(faces[i]) + " names a missing vertex");
      }
      if (m.local_of[v] == Impl::kNone) {
        m.local_of[v] = static_cast<std::uint32_t>(m.used.size());
        m.used.push_back(v);
      }
      local[i][k] = m.local_of[v];
    }
  }
  for (const std::uint32_t u : m.used) m.local_of[u] = Impl::kNone;
  RTCDevice dev = m.device.get();
  RTCGeometry geometry = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  throw_if_embree_failed(dev, "create a triangle set geometry");
  auto* vertices = static_cast<float*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.used.size()));
  auto* triangles = static_cast<Triangle*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, sizeof(Triangle), local.size()));
  if (rtcGetDeviceError(dev) != RTC_ERROR_NONE || !vertices || !triangles) {
    rtcReleaseGeometry(geometry);
    throw ResourceLimit("Embree could not allocate a triangle set of " + std::to_string(faces.size()) + " faces");
  }
  for (std::size_t i = 0; i < m.used.size(); ++i) {
    const Vec3f& p = mesh.positions[m.used[i]];
    if (!finite(p)) {
      rtcReleaseGeometry(geometry);
      throw InvalidInput("TriangleSetOcclusion: vertex " + std::to_string(m.used[i]) + " has a non-finite position");
    }
    vertices[3 * i + 0] = p.x();
    vertices[3 * i + 1] = p.y();
    vertices[3 * i + 2] = p.z();
  }
  std::copy(local.begin(), local.end(), triangles);
  rtcCommitGeometry(geometry);
  m.scene = rtcNewScene(dev);
  // Robust as the mesh's own index: a ray through a shared edge must not slip between triangles.
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_LOW);
  rtcAttachGeometry(m.scene, geometry);
  rtcReleaseGeometry(geometry);  // the scene holds it
  rtcCommitScene(m.scene);
  m.faces = faces.size();
  throw_if_embree_failed(dev, "build a triangle set BVH");
}

bool TriangleSetOcclusion::occluded(const Vec3f& a, const Vec3f& b, float epsilon) const {
  require_finite(a, "occlusion segment start");
  require_finite(b, "occlusion segment end");
  if (!(epsilon >= 0.0f)) throw InvalidInput("TriangleSetOcclusion: occlusion epsilon must be >= 0 (and not NaN)");
  const Vec3f d = b - a;
  const float length = d.norm();
  if (!impl_->scene || length <= 2.0f * epsilon) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = make_ray(a, d / length, epsilon, length - epsilon);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0.0f;
}

void SurfaceQuery::update_faces(std::span<const std::uint32_t> faces) { impl_->update_faces(faces); }
void SurfaceQuery::commit() { impl_->commit(); }
bool SurfaceQuery::needs_commit() const { return impl_->dirty; }
std::size_t SurfaceQuery::overlay_faces() const { return impl_->listed.size(); }

void SurfaceQuery::refit() { impl_->refit(); }
void SurfaceQuery::rebuild() { impl_->rebuild(); }

}  // namespace scanpaint
