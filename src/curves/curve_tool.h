#pragma once
// The curve tool: a StrokeSink (paint/live_path.h), so that whatever feeds the brush (the live path with any
// pose source, `scanpaint trace`, the painter) can trace curves instead. Each stroke's tip points are kept
// until the stroke ends, then traced (trace.h) and added to the network with snapping (network.h). Undo and
// redo work stroke by stroke: undo removes the curves the last stroke added, redo puts them back exactly as
// they were snapped. A chain may be cut at its sharp turns first (CurveToolOptions::corner_angle).

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "core/mesh.h"
#include "core/topology.h"
#include "curves/edge_path.h"
#include "curves/network.h"
#include "curves/trace.h"
#include "paint/live_path.h"
#include "spatial/surface_query.h"

namespace scanpaint::curves {

struct CurveToolOptions {
  //! See TraceOptions (max_distance must be positive).
  TraceOptions trace;
  //! See CurveNetwork::add_curve (mesh units; 0: no snapping).
  float snap_radius = 0;
  //! Cut each traced chain into separate curves where it turns by more than this (radians; 0: never), so
  //! that a patch outline drawn in one stroke has its corners as nodes. A stroke that comes back within the
  //! snap radius of its start is closed first, and cut at its corners only (not where it started).
  double corner_angle = 0;
  //! The arc length over which a turn is measured (chain_corners); 0: four times the mean edge length.
  double corner_window = 0;
};

//! What one stroke did.
struct StrokeResult {
  std::size_t samples = 0;
  std::vector<AddedCurve> curves;
  //! Chains that snapping shrank to one vertex (dropped).
  std::size_t dropped = 0;
};

class CurveTool final : public paint::StrokeSink {
 public:
  //! Keeps references to mesh, topology and query (of this mesh): keep them alive and unchanged. Starts
  //! from `network` (empty: a new one). Throws InvalidInput for a network of another vertex count or bad
  //! options.
  CurveTool(const Mesh& mesh, const Topology& topology, const spatial::SurfaceQuery& query, CurveToolOptions options,
            CurveNetwork network = CurveNetwork());

  //! Records the tip; false (not recorded) for a tip that is not finite.
  bool paint(const paint::BrushPose& pose) override;
  //! Traces the recorded stroke into the network (nothing without samples) and clears the redo history.
  void end_stroke() override;

  //! Removes the curves of the most recent stroke that added any; false when there is none.
  bool undo();
  bool redo();
  bool can_undo() const { return !undo_.empty(); }
  bool can_redo() const { return !redo_.empty(); }
  //! The curves one stroke added, as the network stores them (after snapping), in order.
  using StrokeCurves = std::vector<std::vector<std::uint32_t>>;
  //! The undo and redo steps, oldest first (what a project's journal keeps: session/curve_history.h).
  const std::vector<StrokeCurves>& undo_steps() const { return undo_; }
  const std::vector<StrokeCurves>& redo_steps() const { return redo_; }
  //! Replaces the undo and redo steps, as after recovery: the undo steps must be the network's last curves
  //! in order (the last step its very last ones), and every redo chain must run along mesh edges. Throws
  //! InvalidInput (nothing changes) otherwise.
  void set_history(std::vector<StrokeCurves> undo, std::vector<StrokeCurves> redo);

  const CurveNetwork& network() const { return network_; }
  //! The tip points of the stroke in progress.
  const std::vector<Vec3f>& current_stroke() const { return samples_; }
  //! The result of the last stroke ended (empty before any).
  const StrokeResult& last_stroke() const { return last_; }
  std::size_t strokes() const { return strokes_; }

 private:
  const Mesh& mesh_;
  const Topology& topology_;
  const spatial::SurfaceQuery& query_;
  CurveToolOptions options_;
  std::vector<std::vector<std::uint32_t>> cut_at_corners(std::vector<std::uint32_t> chain);

  CurveNetwork network_;
  std::unique_ptr<EdgePathFinder> finder_;
  double corner_window_ = 0;
  std::vector<Vec3f> samples_;
  StrokeResult last_;
  std::size_t strokes_ = 0;
  // Each entry: the curves one stroke added, as stored (after snapping), in order.
  std::vector<StrokeCurves> undo_, redo_;
};

}  // namespace scanpaint::curves
