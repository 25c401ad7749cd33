// `scanpaint trace`: strokes of a recorded tracker session become a curve network on the mesh (the paper's
// §6), its closed loops cut the mesh into patches, and quadrilateral patches are fitted with bicubic
// B-spline surfaces.

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>

#include "cli/commands.h"
#include "cli/option_checks.h"
#include "core/errors.h"
#include "core/topology.h"
#include "curves/curve_tool.h"
#include "curves/freeform_obj.h"
#include "curves/network.h"
#include "curves/network_file.h"
#include "curves/patches.h"
#include "curves/surface_fit.h"
#include "io/mesh_io.h"
#include "paint/live_path.h"
#include "registration/registration_file.h"
#include "spatial/surface_query.h"
#include "tracking/pose_log.h"

namespace scanpaint::cli {
namespace {

struct TraceCommandOptions {
  std::string mesh, poses, registration, network, output, patches, surfaces;
  int station = 1;
  int object_station = 0;  // 0: station 2 when the log holds it (and it is not the stylus)
  bool no_object_station = false;
  std::optional<double> snap, max_distance;
  double corner_angle_deg = 0;
  int control_points = 0;
  double smoothness = 1e-4;
  std::string weights = "cotangent";
  bool weld = false;
};

// What tracing the log did.
struct TraceTally {
  std::size_t strokes = 0, curves = 0, snapped_ends = 0, dropped = 0;
};

// Traces the strokes of the log (runs of pressed samples) into the tool, through the live path that painting
// uses: the same strokes `replay` would paint.
TraceTally trace_log(const TraceCommandOptions& o, const std::vector<tracking::PoseSample>& samples,
                     const Similarity& mesh_from_tracker, curves::CurveTool& tool) {
  std::optional<int> object_station;
  const auto holds = [&](int station) {
    return std::any_of(samples.begin(), samples.end(), [&](const tracking::PoseSample& s) { return s.station == station; });
  };
  if (o.object_station != 0) {
    if (o.object_station == o.station)
      throw InvalidInput("trace: --object-station " + std::to_string(o.object_station) + " is the stylus's station");
    if (!holds(o.object_station))
      throw InvalidInput("trace: --object-station " + std::to_string(o.object_station) + ": " + o.poses +
                         " holds no sample of that station");
    object_station = o.object_station;
  } else if (!o.no_object_station && o.station != 2 && holds(2)) {
    std::cerr << "trace: the stylus relative to the object's sensor, station 2 of " << o.poses
              << " (--no-object-station to ignore it)\n";
    object_station = 2;
  }
  paint::LiveConfig config;
  config.stylus_station = o.station;
  config.reference_station = object_station;
  paint::LivePath live(config);
  TraceTally tally;
  const auto end = [&] {
    if (tool.current_stroke().empty()) return;
    tool.end_stroke();
    const curves::StrokeResult& r = tool.last_stroke();
    ++tally.strokes;
    tally.curves += r.curves.size();
    tally.dropped += r.dropped;
    for (const curves::AddedCurve& c : r.curves)
      tally.snapped_ends += (c.start.target != curves::SnapTarget::none) + (c.end.target != curves::SnapTarget::none);
  };
  paint::CallbackSink sink([&](const paint::BrushPose& pose) { return tool.paint(pose); }, end);
  for (const tracking::PoseSample& s : samples) live.feed(s, mesh_from_tracker, sink);
  end();
  return tally;
}

void run_trace(const TraceCommandOptions& o) {
  if (io::format_from_extension(o.mesh) == io::MeshFormat::glb && !o.weld)
    std::cerr << "trace: a GLB splits corners between faces; --weld joins them so that curves can cross faces\n";
  if (!o.patches.empty() && io::format_from_extension(o.patches) != io::MeshFormat::ply)
    throw InvalidInput("trace: --patches writes PLY (the patch label is a face property), not " + o.patches);
  curves::HarmonicWeights weights = curves::HarmonicWeights::cotangent;
  if (o.weights == "uniform") weights = curves::HarmonicWeights::uniform;

  // Everything is read and computed before anything is written: bad input leaves no output behind.
  io::ReadOptions read_options;
  read_options.weld = o.weld;
  const Mesh mesh = io::read_mesh(o.mesh, read_options);
  if (mesh.face_count() == 0) throw InvalidInput("trace: " + o.mesh + " has no faces to trace on");
  const Topology topology = build_topology(mesh);
  const std::vector<tracking::PoseSample> samples = tracking::read_pose_log(o.poses);
  Similarity mesh_from_tracker;
  if (!o.registration.empty()) mesh_from_tracker = registration::read_registration(o.registration).mesh_from_tracker;
  curves::CurveNetwork loaded =
      o.network.empty() ? curves::CurveNetwork(mesh.vertex_count()) : curves::read_curves_file(o.network, mesh, topology);
  const std::size_t curves_before = loaded.curves().size();

  const double diagonal = bounds(mesh).diagonal();
  curves::CurveToolOptions tool_options;
  tool_options.snap_radius = static_cast<float>(o.snap.value_or(0.02 * diagonal));
  tool_options.trace.max_distance = static_cast<float>(o.max_distance.value_or(0.02 * diagonal));
  if (!(tool_options.trace.max_distance > 0)) throw InvalidInput("trace: --max-distance must be more than 0");
  tool_options.corner_angle = o.corner_angle_deg * 3.14159265358979323846 / 180.0;

  const spatial::SurfaceQuery query(mesh);
  curves::CurveTool tool(mesh, topology, query, tool_options, std::move(loaded));
  const TraceTally tally = trace_log(o, samples, mesh_from_tracker, tool);
  const curves::CurveNetwork& network = tool.network();
  const curves::NetworkGraph graph = network.graph();
  const curves::PatchLabels labels = curves::label_patches(mesh, topology, network);
  const std::vector<curves::PatchBoundary> boundaries = curves::patch_boundaries(mesh, topology, network, graph, labels);

  std::vector<curves::PatchSummary> summaries;
  std::vector<curves::NamedSurface> surfaces;
  curves::SurfaceFitOptions fit_options;
  fit_options.control_u = fit_options.control_v = o.control_points;
  fit_options.smoothness = o.smoothness;
  std::cout << "traced " << tally.strokes << " strokes into " << tally.curves << " curves (" << tally.snapped_ends
            << " ends snapped"
            << (tally.dropped ? ", " + std::to_string(tally.dropped) + " too short once snapped: dropped" : "")
            << "); the network has " << network.curves().size() << " curves (" << curves_before
            << " before), " << graph.nodes.size() << " nodes, " << graph.arcs.size() << " arcs, " << labels.count
            << " patches\n";
  for (const curves::PatchBoundary& b : boundaries) {
    curves::PatchSummary summary{b.patch, b.faces, b.arcs, b.quadrilateral(), std::nullopt};
    if (b.quadrilateral()) {
      try {
        const curves::SurfaceFit fit = curves::fit_quad_patch(mesh, labels, b, fit_options, weights);
        summary.fit = curves::PatchSummary::Fit{fit.surface.count_u, fit.surface.count_v, fit.samples,
                                                fit.max_deviation, fit.rms_deviation};
        surfaces.push_back({b.patch, fit.surface});
        char line[200];
        std::snprintf(line, sizeof line,
                      "patch %u: %zu faces, bicubic %d x %d control points, %zu vertices: max deviation %.6g, rms %.6g\n",
                      b.patch, b.faces, fit.surface.count_u, fit.surface.count_v, fit.samples, fit.max_deviation,
                      fit.rms_deviation);
        std::cout << line;
      } catch (const InvalidInput& e) {
        std::cout << "patch " << b.patch << ": not fitted: " << e.what() << "\n";
      }
    }
    summaries.push_back(std::move(summary));
  }

  curves::write_curves_file(network, mesh, graph, summaries, o.output);
  std::cout << "wrote " << o.output << "\n";
  if (!o.patches.empty()) {
    io::WriteOptions write_options;
    write_options.face_labels = labels.face_patch;
    write_options.face_label_name = "patch";
    io::write_mesh(mesh, o.patches, write_options);
    std::cout << "wrote " << o.patches << "\n";
  }
  if (!o.surfaces.empty()) {
    curves::write_freeform_obj(mesh, graph, surfaces, o.surfaces);
    std::cout << "wrote " << o.surfaces << " (" << graph.arcs.size() << " curves, " << surfaces.size()
              << " surfaces)\n";
  }
}

}  // namespace

void add_trace_command(CLI::App& app) {
  auto o = std::make_shared<TraceCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "trace", "Trace patch boundaries: the strokes of POSES.csv become a curve network on the mesh (CURVES.json); "
               "optionally the patches it cuts (PLY face property) and B-spline surfaces of four-sided patches (OBJ)");
  cmd->add_option("mesh", o->mesh, "Mesh traced on (.ply .obj .off .stl .glb)")->required();
  cmd->add_option("--poses", o->poses, "POSES.csv: t,x,y,z,qw,qx,qy,qz,pressed; a stroke is a run of pressed samples")
      ->required();
  cmd->add_option("--registration", o->registration,
                  "REG.json from `scanpaint register` (mesh_from_tracker); without it the tracker frame is the mesh's");
  cmd->add_option("--network", o->network, "CURVES.json to add the strokes to (made on the same mesh)");
  cmd->add_option("-o,--output", o->output, "CURVES.json to write: the network, its nodes, arcs and patches (with the fit of each four-sided one)")->required();
  cmd->add_option("--patches", o->patches, "PLY of the mesh with each face's patch as the face property `patch`");
  cmd->add_option("--surfaces", o->surfaces,
                  "OBJ of free-form geometry: every arc (degree-1 B-spline) and a bicubic B-spline surface per "
                  "four-sided patch");
  cmd->add_option("--snap", o->snap,
                  "Snap radius (mesh units): a curve's ends join curves within it (default: 2% of the mesh's bounding "
                  "box diagonal; 0: no snapping)")
      ->check(non_negative_number());
  cmd->add_option("--max-distance", o->max_distance,
                  "A sample farther than this from the surface (mesh units) ends the curve (default: 2% of the "
                  "diagonal)")
      ->check(positive_number());
  cmd->add_option("--corners", o->corner_angle_deg,
                  "Cut a stroke into separate curves where it turns by more than this many degrees (over four edge "
                  "lengths), so that an outline drawn in one stroke has its corners as nodes (default 0: never)")
      ->check(finite_number<double>())
      ->check(CLI::Range(0.0, 180.0));
  cmd->add_option("--control-points", o->control_points,
                  "Control points along each side of a fitted surface (4-64; default: from the patch's vertex count)")
      ->check(CLI::Range(4, 64));
  cmd->add_option("--smoothness", o->smoothness, "Weight of the surfaces' smoothness term (default 1e-4)")
      ->check(non_negative_number());
  cmd->add_option("--weights", o->weights, "Harmonic map weights: cotangent (default) or uniform")
      ->check(CLI::IsMember({"cotangent", "uniform"}));
  cmd->add_option("--station", o->station, "Trace with this station's samples of a multi-station log")
      ->check(CLI::Range(1, 64));
  CLI::Option* object_station =
      cmd->add_option("--object-station", o->object_station,
                      "The station of a sensor fixed to the object (default: station 2 when the log holds it)")
          ->check(CLI::Range(1, 64));
  cmd->add_flag("--no-object-station", o->no_object_station, "Ignore any object sensor in the log")
      ->excludes(object_station);
  cmd->add_flag("--weld", o->weld, "Merge the mesh's vertices at exactly the same position (renumbers vertices)");
  cmd->callback([o] { run_trace(*o); });
}

}  // namespace scanpaint::cli
