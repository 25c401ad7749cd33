#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "paint/brush_file.h"
#include "paint/canvas.h"
#include "paint/live_path.h"
#include "registration/registration_file.h"
#include "tracking/pose_log.h"
#ifdef SCANPAINT_HAVE_SESSION
#include "session/session.h"
#endif

namespace scanpaint::cli {
namespace {

// Nearest rank: the smallest sample with at least q of the samples at or below it.
double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

struct Options {
  std::string mesh, poses, registration, brush, output, project;
  int station = 1;
  //! 0: station 2 when the log holds it (and it is not the stylus).
  int object_station = 0;
  bool no_object_station = false;
  bool stats = false;
  bool recover_only = false;
  bool discard = false;
  bool realtime = false;
  bool echo_samples = false;
  bool weld = false;
};

// What painting the log did, for --stats.
struct ReplayStats {
  std::vector<double> sample_ms;
  std::vector<std::uint8_t> painted;
  std::size_t station_samples = 0, strokes = 0;
  std::optional<int> object_station;
  //! Stylus samples held back because the object's sensor had no fresh sample.
  std::size_t paused_samples = 0;
};

// Paints the stylus station's samples of the log through the live path (a stroke is a run of pressed
// samples; with an object station, re-expressed relative to its sensor and paused while it has no fresh
// sample). `paint_sample` paints one pose, `end_stroke` ends a stroke.
template <typename Paint, typename End>
ReplayStats paint_log(const Options& o, std::optional<int> object_station,
                      const std::vector<tracking::PoseSample>& samples, const Similarity& mesh_from_tracker,
                      std::size_t vertex_count, Paint&& paint_sample, End&& end_stroke) {
  ReplayStats r;
  r.painted.assign(vertex_count, 0);
  r.object_station = object_station;
  paint::LiveConfig config;
  config.stylus_station = o.station;
  config.reference_station = object_station;
  paint::LivePath live(config);
  paint::CallbackSink sink(
      [&](const paint::BrushPose& pose) {
        const auto t_start = std::chrono::steady_clock::now();
        const paint::ChangeSet& changes = paint_sample(pose);
        const auto t_end = std::chrono::steady_clock::now();
        r.sample_ms.push_back(std::chrono::duration<double, std::milli>(t_end - t_start).count());
        // The displacement brush and refinement append vertices: the flags grow with the mesh (indexing past
        // the count at the start corrupted the heap).
        for (const std::uint32_t v : changes.vertices) {
          if (v >= r.painted.size()) r.painted.resize(std::size_t{v} + 1, 0);
          r.painted[v] = 1;
        }
        return true;
      },
      [&] { end_stroke(); });
  const auto start = std::chrono::steady_clock::now();
  const double t0 = samples.empty() ? 0.0 : samples.front().t_s;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const tracking::PoseSample& s = samples[i];
    if (s.station != o.station) {
      if (object_station && s.station == *object_station) live.stylus(s);
      continue;
    }
    ++r.station_samples;
    if (o.realtime)
      std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(std::max(0.0, s.t_s - t0))));
    live.feed(s, mesh_from_tracker, sink);
    // Painted (and, with a project, journaled): what a watcher may count on.
    if (o.echo_samples) {
      std::printf("sample %zu\n", i);
      std::fflush(stdout);
    }
  }
  end_stroke();
  r.strokes = live.strokes();
  r.paused_samples = live.paused_samples();
  return r;
}

void print_stats(const ReplayStats& r, std::size_t vertices) {
  nlohmann::ordered_json j;
  j["samples"] = r.station_samples;
  j["pressed_samples"] = r.sample_ms.size();
  j["strokes"] = r.strokes;
  j["vertices_painted"] = static_cast<std::size_t>(std::count(r.painted.begin(), r.painted.end(), 1));
  j["vertices"] = vertices;
  // The station whose sensor the stylus was taken relative to (the moving object), or null.
  j["object_station"] = r.object_station ? nlohmann::ordered_json(*r.object_station) : nlohmann::ordered_json(nullptr);
  j["paused_samples"] = r.paused_samples;
  j["paint_ms_median"] = percentile(r.sample_ms, 0.5);
  j["paint_ms_p99"] = percentile(r.sample_ms, 0.99);
  std::cout << j.dump(2) << "\n";
}

// A tip finite as a double may not be as the float the brush takes (a pose of 1e300, or a mesh_from_tracker
// that overflows it); the brush would only say "tip is not finite". Said here, before anything is painted or
// written, with the POSES.csv line.
void check_tips_fit(const Options& o, const std::vector<tracking::PoseSample>& samples,
                    const std::vector<std::uint64_t>& lines, const Similarity& mesh_from_tracker) {
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const tracking::PoseSample& s = samples[i];
    if (s.station != o.station || !s.pressed) continue;
    const Eigen::Vector3d tip = mesh_from_tracker.apply(s.position);
    if (tip.allFinite() && tip.cast<float>().allFinite()) continue;
    char where[160];
    std::snprintf(where, sizeof where, "tip (%g, %g, %g) is (%g, %g, %g) in mesh coordinates", s.position.x(),
                  s.position.y(), s.position.z(), tip.x(), tip.y(), tip.z());
    throw IoError(o.poses,
                  std::string(where) + ", beyond single precision" +
                      (o.registration.empty() ? "" : " (through the registration " + o.registration + ")"),
                  FileLocation{i < lines.size() ? std::optional<std::uint64_t>(lines[i]) : std::nullopt, std::nullopt});
  }
}

// The station of the object's sensor for a replay: none with --no-object-station; --object-station's
// (another station than the stylus's, present in the log); else station 2 when the log holds it and it is not
// the stylus's. Said on stderr when chosen automatically.
std::optional<int> object_station_for(const Options& o, const std::vector<tracking::PoseSample>& samples) {
  if (o.no_object_station) return std::nullopt;
  const auto holds = [&](int station) {
    return std::any_of(samples.begin(), samples.end(), [&](const tracking::PoseSample& s) { return s.station == station; });
  };
  if (o.object_station != 0) {
    const std::string n = std::to_string(o.object_station);
    if (o.object_station == o.station)
      throw InvalidInput("replay: --object-station " + n + " is the stylus's station (--station " +
                         std::to_string(o.station) + "); the object's sensor must be another");
    if (!holds(o.object_station))
      throw InvalidInput("replay: --object-station " + n + ": " + o.poses + " holds no sample of station " + n);
    return o.object_station;
  }
  if (o.station == 2 || !holds(2)) return std::nullopt;
  std::cerr << "replay: painting relative to the object's sensor, station 2 of " << o.poses
            << " (--no-object-station to ignore it)\n";
  return 2;
}

void check_output_format(const std::string& output) {
  const io::MeshFormat format = io::format_from_extension(output);
  if (format != io::MeshFormat::ply && format != io::MeshFormat::glb)
    throw InvalidInput("replay writes PLY or GLB (colours per vertex, vertex order kept), not " + output);
}

void replay_plain(const Options& o) {
  if (o.output.empty()) throw InvalidInput("replay: -o,--output is required (or give --project)");
  check_output_format(o.output);
  TerminalProgress progress;
  io::ReadOptions read_options;
  read_options.progress = &progress;
  read_options.weld = o.weld;
  Mesh mesh = io::read_mesh(o.mesh, read_options);
  const bool had_normals = mesh.has_normals();
  std::vector<std::uint64_t> lines;
  const std::vector<tracking::PoseSample> samples = tracking::read_pose_log(o.poses, &lines);
  Similarity mesh_from_tracker;
  if (!o.registration.empty()) mesh_from_tracker = registration::read_registration(o.registration).mesh_from_tracker;
  check_tips_fit(o, samples, lines, mesh_from_tracker);
  const std::optional<int> object_station = object_station_for(o, samples);
  const paint::Brush brush = paint::read_brush_file(o.brush, bounds(mesh).diagonal());

  paint::CanvasOptions canvas_options;
  canvas_options.undo_budget_bytes = 0;  // a replay never undoes
  canvas_options.progress = &progress;
  paint::Canvas canvas(mesh, brush, canvas_options);
  const ReplayStats r = paint_log(
      o, object_station, samples, mesh_from_tracker, mesh.vertex_count(),
      [&](const paint::BrushPose& pose) -> const paint::ChangeSet& { return canvas.paint(pose); },
      [&] { canvas.end_stroke(); });

  io::WriteOptions write_options;
  write_options.normals = had_normals;  // the canvas computes normals it needs; do not add them to the file
  write_options.progress = &progress;
  io::write_mesh(mesh, o.output, write_options);
  if (o.stats) print_stats(r, mesh.vertex_count());
}

#ifdef SCANPAINT_HAVE_SESSION
// With --project: every sample is journaled as it is painted, so a killed replay loses nothing; the next
// run on the project recovers it first (or sets it aside with --discard) and says what it found.
void replay_project(const Options& o) {
  if (!o.output.empty()) check_output_format(o.output);
  // Messages go to stderr when stdout carries --stats JSON or --echo-samples lines.
  std::ostream& say = (o.stats || o.echo_samples) ? std::cerr : std::cout;
  TerminalProgress progress;
  session::SessionOptions options;
  options.canvas.undo_budget_bytes = 0;  // a replay never undoes
  options.canvas.progress = &progress;
  options.recovery = o.discard ? session::Recovery::discard : session::Recovery::replay;
  // Every input is read before anything is written, so that bad input leaves no project behind.
  std::vector<tracking::PoseSample> samples;
  std::optional<registration::RegistrationRecord> registration;
  std::optional<int> object_station;
  if (!o.recover_only) {
    std::vector<std::uint64_t> lines;
    samples = tracking::read_pose_log(o.poses, &lines);
    if (!o.registration.empty()) registration = registration::read_registration(o.registration);
    check_tips_fit(o, samples, lines, registration ? registration->mesh_from_tracker : Similarity{});
    object_station = object_station_for(o, samples);
  }
  std::error_code error;
  std::unique_ptr<session::Session> s;
  std::optional<paint::Brush> brush;
  if (!std::filesystem::exists(o.project, error)) {
    if (o.recover_only) throw IoError(o.project, "no such project to recover");
    if (o.mesh.empty())
      throw InvalidInput("replay: --project " + o.project + " does not exist: give --mesh to make it");
    session::Project project = session::new_project(o.mesh);
    if (o.weld) io::weld_by_position(project.mesh);  // the project keeps the welded mesh; the source hash stays
    brush = paint::read_brush_file(o.brush, bounds(project.mesh).diagonal());
    s = session::Session::create(std::move(project), o.project, options);
    say << "new project " << o.project << " from " << o.mesh << "\n";
  } else {
    s = std::make_unique<session::Session>(o.project, options);
    const session::RecoveryReport& recovery = s->recovery();
    if (recovery.journal_found) {
      say << o.project << ": " << recovery.message << "\n";
    } else if (o.recover_only) {
      say << o.project << ": nothing to recover (no unsaved changes)\n";
    }
    if (!o.mesh.empty() && !o.recover_only)
      say << "painting the project's own mesh (--mesh only makes a new project)\n";
    if (!o.recover_only) brush = paint::read_brush_file(o.brush, bounds(s->mesh()).diagonal());
  }
  if (!o.recover_only) {
    Similarity mesh_from_tracker;
    if (registration) {
      mesh_from_tracker = registration->mesh_from_tracker;
      s->project().registration = std::move(registration);
      s->settings_changed();
    }
    s->set_brush(*brush);
    const ReplayStats r = paint_log(
        o, object_station, samples, mesh_from_tracker, s->mesh().vertex_count(),
        [&](const paint::BrushPose& pose) -> const paint::ChangeSet& { return s->paint(pose); },
        [&] { s->end_stroke(); });
    if (o.stats) print_stats(r, s->mesh().vertex_count());
  }
  s->save();
  say << "saved " << o.project << "\n";
  if (!o.output.empty()) {
    io::WriteOptions write_options;
    write_options.progress = &progress;
    io::write_mesh(s->mesh(), o.output, write_options);
    say << "wrote " << o.output << "\n";
  }
}
#endif

}  // namespace

void add_replay_command(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "replay", "Paint a mesh with a recorded tracker session (POSES.csv) and a brush (BRUSH.json), no window");
  cmd->add_option("--mesh", o->mesh,
                  "Mesh to paint (.ply .obj .off .stl .glb); with --project, only to make a new project");
  cmd->add_option("--poses", o->poses, "POSES.csv: t,x,y,z,qw,qx,qy,qz,pressed; a stroke is a run of pressed samples");
  cmd->add_option("--registration", o->registration,
                  "REG.json from `scanpaint register` (mesh_from_tracker); without it the tracker frame is the mesh's");
  cmd->add_option("--brush", o->brush, "BRUSH.json (see paint/brush_file.h); sizes in mesh units");
  cmd->add_option("-o,--output", o->output,
                  "Painted mesh (.ply or .glb): same vertices, same order (optional with --project)");
  cmd->add_option("--station", o->station, "Paint with this station's samples of a multi-station log")
      ->check(CLI::Range(1, 64));
  CLI::Option* object_station =
      cmd->add_option("--object-station", o->object_station,
                      "The station of a sensor fixed to the object: the stylus is taken relative to it, so the object "
                      "may move after registration (default: station 2 when the log holds it)")
          ->check(CLI::Range(1, 64));
  cmd->add_flag("--no-object-station", o->no_object_station,
                "Ignore any object sensor in the log: the stylus as the tracker reported it")
      ->excludes(object_station);
  cmd->add_flag("--stats", o->stats,
                "Print one JSON object: samples, strokes, vertices painted, per-sample paint time (ms), the object "
                "station used (null for none) and the samples paused for want of its fresh sample");
#ifdef SCANPAINT_HAVE_SESSION
  cmd->add_option("--project", o->project,
                  "Paint into this project (.scanpaint; made from --mesh when absent), journaling every sample so "
                  "that a killed or crashed replay can be recovered; saved at the end");
  cmd->add_flag("--recover", o->recover_only,
                "With --project: recover the unsaved changes of an interrupted run, save, and stop (no painting)");
  cmd->add_flag("--discard", o->discard,
                "With --project: set an interrupted run's journal aside instead of recovering it");
#endif
  cmd->add_flag("--realtime", o->realtime, "Paint at the pace of the log's timestamps, as it was recorded");
  cmd->add_flag("--weld", o->weld,
                "Merge --mesh's vertices at exactly the same position (renumbers vertices; for GLB that splits "
                "corners)");
  cmd->add_flag("--echo-samples", o->echo_samples,
                "Print `sample N` (N: the row in the log) once each sample is painted (and journaled)");
  cmd->callback([o] {
    if (o->project.empty()) {
      if (o->recover_only || o->discard) throw InvalidInput("replay: --recover and --discard need --project");
      if (o->mesh.empty() || o->poses.empty() || o->brush.empty())
        throw InvalidInput("replay: --mesh, --poses and --brush are required");
      replay_plain(*o);
      return;
    }
#ifdef SCANPAINT_HAVE_SESSION
    if (o->recover_only && o->discard) throw InvalidInput("replay: --recover and --discard exclude each other");
    if (!o->recover_only && (o->poses.empty() || o->brush.empty()))
      throw InvalidInput("replay: --poses and --brush are required (or --recover)");
    replay_project(*o);
#endif
  });
}

}  // namespace scanpaint::cli
