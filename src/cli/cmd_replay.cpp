#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "paint/brush_file.h"
#include "paint/canvas.h"
#include "registration/registration_file.h"
#include "tracking/pose_log.h"

namespace scanpaint::cli {
namespace {

// Nearest rank: the smallest sample with at least q of the samples at or below it.
double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

}  // namespace

void add_replay_command(CLI::App& app) {
  struct Options {
    std::string mesh, poses, registration, brush, output;
    int station = 1;
    bool stats = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "replay", "Paint a mesh with a recorded tracker session (POSES.csv) and a brush (BRUSH.json), no window");
  cmd->add_option("--mesh", o->mesh, "Mesh to paint (.ply .obj .off .stl .glb)")->required();
  cmd->add_option("--poses", o->poses, "POSES.csv: t,x,y,z,qw,qx,qy,qz,pressed; a stroke is a run of pressed samples")
      ->required();
  cmd->add_option("--registration", o->registration,
                  "REG.json from `scanpaint register` (mesh_from_tracker); without it the tracker frame is the mesh's");
  cmd->add_option("--brush", o->brush, "BRUSH.json (see paint/brush_file.h); sizes in mesh units")->required();
  cmd->add_option("-o,--output", o->output, "Painted mesh (.ply or .glb): same vertices, same order")->required();
  cmd->add_option("--station", o->station, "Paint with this station's samples of a multi-station log")
      ->check(CLI::Range(1, 64));
  cmd->add_flag("--stats", o->stats,
                "Print one JSON object: samples, strokes, vertices painted, per-sample paint time (ms)");
  cmd->callback([o] {
    const MeshFormat out_format = format_from_extension(o->output);
    if (out_format != MeshFormat::ply && out_format != MeshFormat::glb)
      throw InvalidInput("replay writes PLY or GLB (colours per vertex, vertex order kept), not " + o->output);
    TerminalProgress progress;
    ReadOptions read_options;
    read_options.progress = &progress;
    Mesh mesh = read_mesh(o->mesh, read_options);
    const bool had_normals = mesh.has_normals();
    const std::vector<tracking::PoseSample> samples = tracking::read_pose_log(o->poses);
    Similarity mesh_from_tracker;
    if (!o->registration.empty()) mesh_from_tracker = read_registration(o->registration).mesh_from_tracker;
    const paint::Brush brush = paint::read_brush_file(o->brush, bounds(mesh).diagonal());

    paint::CanvasOptions canvas_options;
    canvas_options.undo_budget_bytes = 0;  // a replay never undoes
    canvas_options.progress = &progress;
    paint::Canvas canvas(mesh, brush, canvas_options);

    std::vector<double> sample_ms;
    std::vector<std::uint8_t> painted(mesh.vertex_count(), 0);
    std::size_t station_samples = 0, strokes = 0;
    const Eigen::Quaterniond rotation = mesh_from_tracker.rotation;
    for (const tracking::PoseSample& s : samples) {
      if (s.station != o->station) continue;
      ++station_samples;
      if (!s.pressed) {
        canvas.end_stroke();
        continue;
      }
      if (!canvas.in_stroke()) {
        canvas.begin_stroke();
        ++strokes;
      }
      paint::BrushPose pose;
      pose.tip = mesh_from_tracker.apply(s.position).cast<float>();
      pose.orientation = (rotation * s.orientation).normalized().cast<float>();
      const auto t0 = std::chrono::steady_clock::now();
      const paint::ChangeSet& changes = canvas.paint(pose);
      const auto t1 = std::chrono::steady_clock::now();
      sample_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      for (const std::uint32_t v : changes.vertices) painted[v] = 1;
    }
    canvas.end_stroke();

    WriteOptions write_options;
    write_options.normals = had_normals;  // the canvas computes normals it needs; do not add them to the file
    write_options.progress = &progress;
    write_mesh(mesh, o->output, write_options);

    if (o->stats) {
      nlohmann::ordered_json j;
      j["samples"] = station_samples;
      j["pressed_samples"] = sample_ms.size();
      j["strokes"] = strokes;
      j["vertices_painted"] = static_cast<std::size_t>(std::count(painted.begin(), painted.end(), 1));
      j["vertices"] = mesh.vertex_count();
      j["paint_ms_median"] = percentile(sample_ms, 0.5);
      j["paint_ms_p99"] = percentile(sample_ms, 0.99);
      std::cout << j.dump(2) << "\n";
    }
  });
}

}  // namespace scanpaint::cli
