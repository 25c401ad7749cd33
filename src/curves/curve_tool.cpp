#include "curves/curve_tool.h"

#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint::curves {

CurveTool::CurveTool(const Mesh& mesh, const Topology& topology, const spatial::SurfaceQuery& query, CurveToolOptions options,
                     CurveNetwork network)
    : mesh_(mesh), topology_(topology), query_(query), options_(options), network_(std::move(network)) {
  if (network_.vertex_count() == 0 && network_.empty()) network_ = CurveNetwork(mesh.vertex_count());
  if (network_.vertex_count() != mesh.vertex_count())
    throw InvalidInput("curve tool: a network of " + std::to_string(network_.vertex_count()) + " vertices for a mesh of " +
                       std::to_string(mesh.vertex_count()));
  if (!(options_.trace.max_distance > 0) || !std::isfinite(options_.trace.max_distance))
    throw InvalidInput("curve tool: the surface tolerance must be positive and finite, not " +
                       std::to_string(options_.trace.max_distance));
  if (!(options_.snap_radius >= 0) || !std::isfinite(options_.snap_radius))
    throw InvalidInput("curve tool: the snap radius must be finite and not negative");
  if (!(options_.corner_angle >= 0) || !std::isfinite(options_.corner_angle) || !(options_.corner_window >= 0) ||
      !std::isfinite(options_.corner_window))
    throw InvalidInput("curve tool: the corner angle and window must be finite and not negative");
  finder_ = std::make_unique<EdgePathFinder>(mesh_, topology_.vertex_vertices);
  corner_window_ = options_.corner_window > 0 ? options_.corner_window : 4.0 * mean_edge_length(mesh_, topology_);
}

std::vector<std::vector<std::uint32_t>> CurveTool::cut_at_corners(std::vector<std::uint32_t> chain) {
  if (options_.corner_angle <= 0 || !(corner_window_ > 0)) return {std::move(chain)};
  const double snap = options_.snap_radius;
  const Vec3f gap = mesh_.positions[chain.back()] - mesh_.positions[chain.front()];
  if (chain.front() != chain.back() && snap > 0 && chain.size() > 3 && gap.norm() <= snap &&
      chain_length(mesh_, chain) > 3.0 * snap) {
    const std::vector<std::uint32_t> bridge = finder_->path(chain.back(), chain.front(), nullptr, 3.0 * snap);
    if (!bridge.empty()) chain.insert(chain.end(), bridge.begin() + 1, bridge.end());
  }
  const std::vector<std::size_t> corners = chain_corners(mesh_, chain, corner_window_, options_.corner_angle);
  std::vector<std::vector<std::uint32_t>> pieces;
  if (chain.size() > 3 && chain.front() == chain.back()) {
    if (corners.empty()) return {std::move(chain)};
    // Round the loop from its first corner, cut at the others, back to the first.
    const std::size_t n = chain.size() - 1;
    std::vector<std::uint32_t> piece{chain[corners[0]]};
    std::size_t next = 1;
    for (std::size_t k = 1; k <= n; ++k) {
      const std::size_t i = (corners[0] + k) % n;
      piece.push_back(chain[i]);
      if (k == n || (next < corners.size() && i == corners[next])) {
        pieces.push_back(piece);
        piece = {chain[i]};
        ++next;
      }
    }
    return pieces;
  }
  std::size_t begin = 0;
  for (const std::size_t c : corners) {
    if (c == 0 || c + 1 >= chain.size()) continue;
    pieces.emplace_back(chain.begin() + static_cast<std::ptrdiff_t>(begin), chain.begin() + static_cast<std::ptrdiff_t>(c) + 1);
    begin = c;
  }
  pieces.emplace_back(chain.begin() + static_cast<std::ptrdiff_t>(begin), chain.end());
  return pieces;
}

bool CurveTool::paint(const paint::BrushPose& pose) {
  if (!pose.tip.allFinite()) return false;
  samples_.push_back(pose.tip);
  return true;
}

void CurveTool::end_stroke() {
  if (samples_.empty()) return;
  last_ = {};
  last_.samples = samples_.size();
  std::vector<std::vector<std::uint32_t>> added;
  for (TracedChain& chain : trace_stroke(mesh_, topology_, query_, samples_, options_.trace))
    for (std::vector<std::uint32_t>& piece : cut_at_corners(std::move(chain.vertices))) {
      const std::optional<AddedCurve> curve =
          network_.add_curve(std::move(piece), mesh_, topology_.vertex_vertices, options_.snap_radius);
      if (!curve) {
        ++last_.dropped;
        continue;
      }
      last_.curves.push_back(*curve);
      added.push_back(network_.curves()[curve->index].vertices);
    }
  samples_.clear();
  ++strokes_;
  if (!added.empty()) {
    undo_.push_back(std::move(added));
    redo_.clear();
  }
}

void CurveTool::set_history(std::vector<StrokeCurves> undo, std::vector<StrokeCurves> redo) {
  std::size_t end = network_.curves().size();
  for (std::size_t s = undo.size(); s-- > 0;) {
    if (undo[s].size() > end) throw InvalidInput("curve tool: the undo steps hold more curves than the network");
    for (std::size_t k = undo[s].size(); k-- > 0;)
      if (network_.curves()[--end].vertices != undo[s][k])
        throw InvalidInput("curve tool: undo step " + std::to_string(s) + " is not the network's curves");
  }
  CurveNetwork check(network_.vertex_count());
  for (const StrokeCurves& step : redo)
    for (const std::vector<std::uint32_t>& chain : step) check.add_curve_exact(chain, topology_.vertex_vertices);
  undo_ = std::move(undo);
  redo_ = std::move(redo);
}

bool CurveTool::undo() {
  if (undo_.empty()) return false;
  for (std::size_t i = 0; i < undo_.back().size(); ++i) network_.remove_last();
  redo_.push_back(std::move(undo_.back()));
  undo_.pop_back();
  return true;
}

bool CurveTool::redo() {
  if (redo_.empty()) return false;
  for (const std::vector<std::uint32_t>& chain : redo_.back()) network_.add_curve_exact(chain, topology_.vertex_vertices);
  undo_.push_back(std::move(redo_.back()));
  redo_.pop_back();
  return true;
}

}  // namespace scanpaint::curves
