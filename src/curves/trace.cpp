#include "curves/trace.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <unordered_map>

#include "core/errors.h"
#include "curves/edge_path.h"

namespace scanpaint::curves {
namespace {

double trace_point_segment_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b) {
  const Vec3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// The chain being built, with the arc length at each vertex and where each vertex last sits in it, so
// that a short loop can be cut out when the chain comes back to a vertex.
class ChainBuilder {
 public:
  ChainBuilder(const Mesh& mesh, double min_loop) : mesh_(mesh), min_loop_(min_loop) {}

  bool empty() const { return vertices_.empty(); }
  std::uint32_t back() const { return vertices_.back(); }

  void append(std::uint32_t v) {
    if (!vertices_.empty() && vertices_.back() == v) return;
    const double at = vertices_.empty()
                          ? 0.0
                          : arc_.back() + (mesh_.positions[v] - mesh_.positions[vertices_.back()]).cast<double>().norm();
    if (const auto it = index_.find(v); it != index_.end() && at - arc_[it->second] < min_loop_) {
      for (std::size_t i = it->second + 1; i < vertices_.size(); ++i) index_.erase(vertices_[i]);
      vertices_.resize(it->second + 1);
      arc_.resize(it->second + 1);
      return;
    }
    index_[v] = vertices_.size();
    vertices_.push_back(v);
    arc_.push_back(at);
  }

  std::vector<std::uint32_t> take() {
    std::vector<std::uint32_t> out = std::move(vertices_);
    vertices_.clear();
    arc_.clear();
    index_.clear();
    return out;
  }

 private:
  const Mesh& mesh_;
  double min_loop_;
  std::vector<std::uint32_t> vertices_;
  std::vector<double> arc_;
  std::unordered_map<std::uint32_t, std::size_t> index_;
};

}  // namespace

double mean_edge_length(const Mesh& mesh, const Topology& topology) {
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t v = 0; v < topology.vertex_vertices.rows(); ++v)
    for (const std::uint32_t w : topology.vertex_vertices.row(v))
      if (w > v) {
        sum += (mesh.positions[w] - mesh.positions[v]).cast<double>().norm();
        ++count;
      }
  return count == 0 ? 0.0 : sum / static_cast<double>(count);
}

std::vector<TracedChain> trace_stroke(const Mesh& mesh, const Topology& topology, const spatial::SurfaceQuery& query,
                                      std::span<const Vec3f> samples, const TraceOptions& options) {
  if (!(options.max_distance > 0) || !std::isfinite(options.max_distance))
    throw InvalidInput("trace: the surface tolerance must be positive and finite, not " +
                       std::to_string(options.max_distance));
  if (!(options.corridor >= 0) || !std::isfinite(options.corridor) || !(options.min_loop >= 0) ||
      !std::isfinite(options.min_loop))
    throw InvalidInput("trace: the corridor and the loop length must be finite and not negative");
  const double corridor = options.corridor > 0 ? options.corridor : 2.0 * mean_edge_length(mesh, topology);
  const double min_loop = options.min_loop > 0 ? options.min_loop : 4.0 * corridor;

  EdgePathFinder finder(mesh, topology.vertex_vertices);
  ChainBuilder chain(mesh, min_loop);
  std::vector<TracedChain> out;
  std::size_t first = 0, last = 0;
  std::optional<Vec3d> previous_point;  // surface point of the chain's last sample

  const auto finish = [&] {
    std::vector<std::uint32_t> vertices = chain.take();
    if (vertices.size() >= 2) out.push_back({std::move(vertices), first, last});
    previous_point.reset();
  };

  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!samples[i].allFinite()) throw InvalidInput("trace: sample " + std::to_string(i) + " is not finite");
    const std::optional<spatial::ClosestPoint> hit = query.closest_point(samples[i], options.max_distance);
    if (!hit) {
      finish();
      continue;
    }
    const Triangle& t = mesh.triangles[hit->face];
    std::uint32_t vertex = t[0];
    for (const std::uint32_t c : t)
      if ((mesh.positions[c] - hit->point).squaredNorm() < (mesh.positions[vertex] - hit->point).squaredNorm()) vertex = c;
    const Vec3d point = hit->point.cast<double>();
    if (chain.empty()) {
      chain.append(vertex);
      first = last = i;
      previous_point = point;
      continue;
    }
    if (vertex != chain.back()) {
      const Vec3d a = *previous_point;
      std::vector<std::uint32_t> path;
      for (int widen = 0; widen < 3 && path.empty(); ++widen) {
        const double radius = corridor * static_cast<double>(1 << widen);
        path = finder.path(chain.back(), vertex, [&](std::uint32_t v) {
          return trace_point_segment_distance(mesh.positions[v].cast<double>(), a, point) <= radius;
        });
      }
      if (path.empty()) path = finder.path(chain.back(), vertex);
      if (path.empty()) {  // another component: the chain ends here and a new one starts
        finish();
        chain.append(vertex);
        first = last = i;
        previous_point = point;
        continue;
      }
      for (std::size_t k = 1; k < path.size(); ++k) chain.append(path[k]);
    }
    last = i;
    previous_point = point;
  }
  finish();
  return out;
}

std::vector<std::size_t> chain_corners(const Mesh& mesh, const std::vector<std::uint32_t>& chain, double window,
                                       double min_angle) {
  if (!(window > 0) || !std::isfinite(window) || !std::isfinite(min_angle))
    throw InvalidInput("chain corners: the window must be positive and the angle finite");
  const bool closed = chain.size() > 3 && chain.front() == chain.back();
  // A closed chain is unrolled three times (without its repeated last vertex) and the middle copy examined.
  std::vector<std::uint32_t> walk;
  const std::size_t n = closed ? chain.size() - 1 : chain.size();
  const std::size_t copies = closed ? 3 : 1;
  for (std::size_t c = 0; c < copies; ++c) walk.insert(walk.end(), chain.begin(), chain.begin() + static_cast<std::ptrdiff_t>(n));
  std::vector<double> arc(walk.size(), 0.0);
  for (std::size_t i = 1; i < walk.size(); ++i)
    arc[i] = arc[i - 1] + (mesh.positions[walk[i]] - mesh.positions[walk[i - 1]]).cast<double>().norm();
  const std::size_t first = closed ? n : 0, last = closed ? 2 * n : n;  // examined: [first, last)
  std::vector<double> turn(walk.size(), -1.0);
  std::size_t back = 0, ahead = 0;
  for (std::size_t i = first; i < last; ++i) {
    while (back + 1 < i && arc[i] - arc[back + 1] >= window) ++back;
    if (ahead < i) ahead = i;
    while (ahead < walk.size() && arc[ahead] - arc[i] < window) ++ahead;
    if (arc[i] - arc[back] < window || ahead >= walk.size()) continue;
    const Vec3d in = (mesh.positions[walk[i]] - mesh.positions[walk[back]]).cast<double>();
    const Vec3d out = (mesh.positions[walk[ahead]] - mesh.positions[walk[i]]).cast<double>();
    if (in.norm() == 0 || out.norm() == 0) continue;
    turn[i] = std::acos(std::clamp(in.normalized().dot(out.normalized()), -1.0, 1.0));
  }
  if (closed)  // the copies either side turn as the middle one does
    for (std::size_t i = first; i < last; ++i) turn[i - n] = turn[i + n] = turn[i];
  std::vector<std::size_t> corners;
  for (std::size_t i = first; i < last; ++i) {
    if (turn[i] <= min_angle) continue;
    bool sharpest = true;
    for (std::size_t j = i; j-- > 0 && arc[i] - arc[j] < window;)
      if (turn[j] >= turn[i]) sharpest = false;  // ties go to the earlier vertex
    for (std::size_t j = i + 1; sharpest && j < walk.size() && arc[j] - arc[i] < window; ++j)
      if (turn[j] > turn[i]) sharpest = false;
    if (sharpest) corners.push_back(i - first);
  }
  return corners;
}

}  // namespace scanpaint::curves
