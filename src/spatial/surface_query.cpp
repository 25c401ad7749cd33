#include "spatial/surface_query.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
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

struct ClosestPointSearch {
  const float* vertices;  // xyz per vertex, stride 3
  const Triangle* triangles;
  Vec3f query;
  ClosestPoint best;
  bool found = false;
};

bool closest_point_callback(RTCPointQueryFunctionArguments* args) {
  auto* search = static_cast<ClosestPointSearch*>(args->userPtr);
  const Triangle& t = search->triangles[args->primID];
  const auto vertex = [&](std::uint32_t i) { return Eigen::Map<const Vec3f>(search->vertices + 3 * std::size_t{i}); };
  const Vec3f a = vertex(t[0]), b = vertex(t[1]), c = vertex(t[2]);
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
  search->best.face = args->primID;
  search->best.u = hit.u;
  search->best.v = hit.v;
  search->best.distance = distance;
  // Shrinking the radius lets Embree cull every node farther than the best triangle so far.
  args->query->radius = distance;
  return true;
}

struct FacesWithinSearch {
  const float* vertices;
  const Triangle* triangles;
  Vec3f query;
  float radius;
  std::vector<std::uint32_t>* faces;
  std::vector<float>* distances;
};

bool faces_within_callback(RTCPointQueryFunctionArguments* args) {
  auto* search = static_cast<FacesWithinSearch*>(args->userPtr);
  const Triangle& t = search->triangles[args->primID];
  const auto vertex = [&](std::uint32_t i) { return Eigen::Map<const Vec3f>(search->vertices + 3 * std::size_t{i}); };
  const Vec3f a = vertex(t[0]), b = vertex(t[1]), c = vertex(t[2]);
  const Vec3f& q = search->query;
  const float radius2 = search->radius * search->radius;
  const Vec3f below = a.cwiseMin(b).cwiseMin(c) - q;
  const Vec3f above = q - a.cwiseMax(b).cwiseMax(c);
  if (below.cwiseMax(above).cwiseMax(0.0f).squaredNorm() > radius2) return false;
  const double distance2 = closest_point_on_triangle(q, a, b, c).distance_squared;
  if (distance2 <= static_cast<double>(search->radius) * search->radius) {
    search->faces->push_back(args->primID);
    if (search->distances) search->distances->push_back(static_cast<float>(std::sqrt(distance2)));
  }
  return false;  // the radius stays: every triangle inside it is wanted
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
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  float* vertices = nullptr;  // Embree's padded copy of mesh.positions
  const Triangle* shared_triangles = nullptr;
  std::size_t vertex_count = 0;
  std::size_t face_count = 0;

  explicit Impl(const Mesh& m) : mesh(m), device(shared_device()) { build(); }
  ~Impl() { release(); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void release() {
    if (scene) rtcReleaseScene(scene);
    if (geometry) rtcReleaseGeometry(geometry);
    scene = nullptr;
    geometry = nullptr;
    vertices = nullptr;
    shared_triangles = nullptr;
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
      // The index buffer is shared, not copied: the mesh outlives this object by contract.
      shared_triangles = mesh.triangles.data();
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, shared_triangles, 0,
                                 sizeof(Triangle), face_count);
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
    if (mesh.positions.size() != vertex_count || mesh.triangles.size() != face_count ||
        (face_count > 0 && mesh.triangles.data() != shared_triangles)) {
      rebuild();  // the arrays were resized or moved: a refit would read stale memory
      return;
    }
    if (face_count == 0) return;
    copy_positions();
    rtcUpdateGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(geometry);
    rtcCommitScene(scene);
    throw_if_embree_failed(device.get(), "refit the BVH");
  }
};

SurfaceQuery::SurfaceQuery(const Mesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}
SurfaceQuery::~SurfaceQuery() = default;

std::optional<ClosestPoint> SurfaceQuery::closest_point(const Vec3f& p, float max_distance) const {
  require_finite(p, "closest-point query point");
  if (std::isnan(max_distance)) throw InvalidInput("SurfaceQuery: closest-point max_distance is NaN");
  if (impl_->face_count == 0 || max_distance < 0) return std::nullopt;
  ClosestPointSearch search{impl_->vertices, impl_->shared_triangles, p, {}, false};
  RTCPointQuery query;
  query.x = p.x();
  query.y = p.y();
  query.z = p.z();
  query.time = 0.0f;
  query.radius = max_distance;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, closest_point_callback, &search);
  if (!search.found) return std::nullopt;
  return search.best;
}

void SurfaceQuery::faces_within(const Vec3f& p, float radius, std::vector<std::uint32_t>& faces,
                                std::vector<float>* distances) const {
  require_finite(p, "faces_within query point");
  if (std::isnan(radius)) throw InvalidInput("SurfaceQuery: faces_within radius is NaN");
  if (impl_->face_count == 0 || radius < 0) return;
  FacesWithinSearch search{impl_->vertices, impl_->shared_triangles, p, radius, &faces, distances};
  RTCPointQuery query;
  query.x = p.x();
  query.y = p.y();
  query.z = p.z();
  query.time = 0.0f;
  query.radius = radius;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, faces_within_callback, &search);
}

std::optional<RayHit> SurfaceQuery::intersect(const Vec3f& origin, const Vec3f& direction, float t_min,
                                              float t_max) const {
  require_finite(origin, "ray origin");
  require_finite(direction, "ray direction");
  const float length = direction.norm();
  if (!(length > 0.0f)) throw InvalidInput("SurfaceQuery: ray direction is zero");
  if (!(t_min >= 0.0f)) throw InvalidInput("SurfaceQuery: ray t_min must be >= 0 (and not NaN)");
  if (std::isnan(t_max)) throw InvalidInput("SurfaceQuery: ray t_max is NaN");
  if (impl_->face_count == 0 || t_min > t_max) return std::nullopt;

  RTCRayHit rayhit;
  rayhit.ray = make_ray(origin, direction / length, t_min, t_max);
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcIntersect1(impl_->scene, &context, &rayhit);
  if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;

  RayHit hit;
  hit.t = rayhit.ray.tfar;
  hit.face = rayhit.hit.primID;
  hit.u = rayhit.hit.u;
  hit.v = rayhit.hit.v;
  // The point from the barycentrics lies on the triangle itself, not a rounding step off it.
  const Triangle& t = impl_->shared_triangles[hit.face];
  const auto vertex = [&](std::uint32_t i) { return Eigen::Map<const Vec3f>(impl_->vertices + 3 * std::size_t{i}); };
  hit.point = (1.0f - hit.u - hit.v) * vertex(t[0]) + hit.u * vertex(t[1]) + hit.v * vertex(t[2]);
  return hit;
}

bool SurfaceQuery::occluded(const Vec3f& a, const Vec3f& b, float epsilon) const {
  require_finite(a, "occlusion segment start");
  require_finite(b, "occlusion segment end");
  if (!(epsilon >= 0.0f)) throw InvalidInput("SurfaceQuery: occlusion epsilon must be >= 0 (and not NaN)");
  const Vec3f d = b - a;
  const float length = d.norm();
  if (impl_->face_count == 0 || length <= 2.0f * epsilon) return false;
  RTCRay ray = make_ray(a, d / length, epsilon, length - epsilon);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

void SurfaceQuery::occluded_many(const Vec3f& from, std::span<const Vec3f> targets, float epsilon,
                                 std::span<std::uint8_t> blocked) const {
  require_finite(from, "occlusion origin");
  if (!(epsilon >= 0.0f)) throw InvalidInput("SurfaceQuery: occlusion epsilon must be >= 0 (and not NaN)");
  if (blocked.size() != targets.size()) {
    throw InvalidInput("SurfaceQuery: occluded_many needs one output per target (" + std::to_string(targets.size()) +
                       " targets, " + std::to_string(blocked.size()) + " outputs)");
  }
  if (impl_->face_count == 0) {
    std::fill(blocked.begin(), blocked.end(), std::uint8_t{0});
    return;
  }
  // One ray at a time: measured faster here than Embree's 16-wide packets (12.6 ms) and its ray streams
  // (14.1 ms) for the 35,947 vertices of the bunny seen from one point (8.2 ms), because rays to vertices
  // in index order diverge too much to share a traversal. Large batches are split across threads.
  const auto trace = [&](std::size_t begin, std::size_t end) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (std::size_t i = begin; i < end; ++i) {
      require_finite(targets[i], "occlusion target");
      const Vec3f d = targets[i] - from;
      const float length = d.norm();
      blocked[i] = 0;
      if (length <= 2.0f * epsilon) continue;
      RTCRay ray = make_ray(from, d / length, epsilon, length - epsilon);
      rtcOccluded1(impl_->scene, &context, &ray);
      blocked[i] = ray.tfar < 0.0f ? 1 : 0;  // Embree sets tfar to -inf on a hit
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

void SurfaceQuery::refit() { impl_->refit(); }
void SurfaceQuery::rebuild() { impl_->rebuild(); }

}  // namespace scanpaint
