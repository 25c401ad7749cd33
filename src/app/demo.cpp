#include "app/demo.h"

#include <chrono>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <ostream>
#include <thread>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "app/projector_output.h"
#include "paint/solid_texture.h"
#include "projector/calibration.h"
#include "projector/projector_file.h"
#include "projector/virtual_projector.h"
#include "render/gl_error.h"
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "render/image.h"
#include "render/null_renderer.h"
#include "render/projector_renderer.h"
#include "render/snapshot.h"
#include "spatial/surface_query.h"

namespace scanpaint::app {

namespace {

constexpr std::array<Rgba8, 2> kDemoTextureColors{Rgba8{250, 120, 20, 255}, Rgba8{20, 190, 200, 255}};

paint::Brush solid_brush(paint::BrushShapeKind kind, float r, Rgba8 color) {
  paint::Brush b;
  b.shape.kind = kind;
  b.shape.radius = r;
  b.shape.length = 2 * r;
  b.shape.height = 3 * r;
  b.source = std::make_shared<paint::SolidColor>(color);
  return b;
}

// The projector of the headless demo: a virtual one (hidden intrinsics, distortion and pose, 1280×720) aimed
// at the object where it now is, calibrated from its crosshairs' virtual touches (40, Fastrak noise) as a
// user would with the stylus, draws the paint (paint only) through the GPU pass: <stem>-projector.png, and its
// calibration <stem>-projector.json.
void write_demo_projector(Painter& painter, const DemoOptions& options, std::ostream& out, DemoReport& report) {
  // The projector has its own renderer, in the same headless context.
  ProjectorOutput output(painter.document(), painter.stylus(), painter.messages());
  output.predict = false;
  const std::optional<ProjectorPlacement> placed = output.placement(std::chrono::steady_clock::now());
  if (!placed) {
    out << "projector: the object's pose is unknown (no registration or no object sensor sample): no projector image\n";
    return;
  }
  const Mesh& mesh = painter.document().mesh();
  const Similarity tracker_from_mesh = placed->mesh_from_tracker.inverse();
  Mesh scene;
  scene.positions.reserve(mesh.vertex_count());
  for (const Vec3f& p : mesh.positions) scene.positions.push_back(tracker_from_mesh.apply(p.cast<double>()).cast<float>());
  scene.triangles = mesh.triangles;
  projector::VirtualProjectorOptions hidden_options;
  hidden_options.width = 1280;
  hidden_options.height = 720;
  hidden_options.seed = options.seed;
  const projector::ProjectorModel hidden = projector::random_projector(scene, hidden_options);
  projector::add_backdrop(scene, hidden);
  projector::TouchOptions touch_options;
  touch_options.count = 40;
  touch_options.seed = options.seed;
  const projector::VirtualTouches touches = projector::virtual_touches(scene, hidden, touch_options);
  projector::CalibrationOptions calibration_options;
  calibration_options.tracker_units = painter.document().tracker_units;
  const projector::CalibrationResult calibration =
      projector::calibrate_projector(touches.touches, hidden.width, hidden.height, calibration_options);
  projector::ProjectorRecord record;
  record.model = calibration.model;
  record.rms_px = calibration.rms_px;
  record.rms_mm = calibration.rms_mm;
  record.tracker_units = calibration_options.tracker_units;
  record.touches = calibration.touches;
  record.inliers = calibration.inliers;
  record.warnings = calibration.warnings;
  output.set_record(record);
  render::GlProjectorRenderer projector_renderer(record.model);
  output.flush(projector_renderer);
  projector_renderer.draw_object(placed->mesh_from_tracker);
  const std::string stem = options.mesh.stem().string() + "-projector";
  const auto image_path = options.output_dir / (stem + ".png");
  const auto record_path = options.output_dir / (stem + ".json");
  render::write_png(projector_renderer.read_pixels(), image_path);
  projector::write_projector(record, record_path);
  report.files.push_back(record_path);
  report.files.push_back(image_path);
  const double off_px = projector::reprojection_difference_px(hidden, record.model, touches.lit_points);
  out << "projector: a virtual " << hidden.width << "x" << hidden.height << " projector calibrated from "
      << calibration.touches << " virtual touches (rms " << calibration.rms_px << " px, " << calibration.rms_mm
      << " mm; " << off_px << " px from the hidden one over the lit spots) shows the paint\n";
}

}  // namespace

DemoSession::DemoSession(Painter& painter, TrackerSession& tracker, DemoOptions options)
    : painter_(painter), tracker_(tracker), options_(std::move(options)) {
  phase_started_ = std::chrono::steady_clock::now();
}

void DemoSession::fail(const std::string& why) {
  failure_ = why;
  status_ = "failed: " + why;
  phase_ = Phase::failed;
  painter_.messages().error("demo: " + why);
}

void DemoSession::start_scan() {
  if (!painter_.document().has_mesh()) return fail("no mesh is open");
  start_colors_ = painter_.document().mesh().colors;
  start_materials_ = painter_.document().mesh().materials;
  start_positions_ = painter_.document().mesh().positions;
  painter_.document().wizard()->reset();
  // The stylus on station 1 and the object's sensor on station 2: registration samples and paint are taken
  // relative to the object, so that it can be moved after the registration.
  if (!painter_.stylus().set_tracker_stations(1, 2)) return fail("cannot use stations 1 and 2");
  TrackerSettings settings;
  settings.kind = TrackerKind::virtual_fastrak;
  settings.seed = options_.seed;
  settings.reference_station = 2;
  settings.script.kind = tracking::HandScript::Kind::scan;
  settings.script.scan_count = options_.quick ? 300 : 900;
  // The two stations share the device's rate: one stylus sample per point.
  settings.script.scan_point_s = 2.0 / settings.rate_hz;
  try {
    tracker_.start(settings, &painter_.document().mesh());
  } catch (const std::exception& e) {
    return fail(std::string("cannot start the virtual Fastrak: ") + e.what());
  }
  script_end_seen_.reset();
  painter_.document().tracker_units = tracker_.units();
  painter_.stylus().tracker_painting = false;
  phase_ = Phase::scanning;
  phase_started_ = std::chrono::steady_clock::now();
  status_ = "collecting samples with the virtual stylus";
  painter_.messages().info("demo: " + status_);
}

void DemoSession::register_samples() {
  RegistrationWizard& wizard = *painter_.document().wizard();
  report_.registration_samples = wizard.samples().size();
  const double inches_per_unit = tracker_.virtual_inches_per_mesh_unit().value_or(1.0);
  if (!painter_.document().wizard_auto(1.0 / inches_per_unit)) return fail("automatic registration failed");
  report_.registration = wizard.record();
  // Compare with the placement the virtual Fastrak hid.
  const Similarity truth = tracker_.virtual_world()->mesh_from_tracker();
  const Similarity estimate = wizard.mesh_from_tracker();
  const Aabb box = bounds(painter_.document().mesh());
  double worst = 0;
  for (int i = 0; i < 8; ++i) {
    const Vec3d corner((i & 1 ? box.max : box.min).x(), (i & 2 ? box.max : box.min).y(),
                       (i & 4 ? box.max : box.min).z());
    worst = std::max(worst, (estimate.apply(truth.inverse().apply(corner)) - corner).norm());
  }
  report_.registration_error = worst;
  report_.registration_error_relative = worst / box.diagonal();
  painter_.messages().info("demo: registered " + std::to_string(report_.registration_samples) +
                           " samples; error against the hidden placement " +
                           std::to_string(100 * report_.registration_error_relative) + "% of the mesh size");
  if (report_.registration_error_relative > 0.05) return fail("the automatic registration is off by more than 5%");
  start_strokes();
}

std::vector<DemoSession::Stroke> DemoSession::plan_strokes() const {
  const Mesh& mesh = painter_.document().mesh();
  const Aabb box = bounds(mesh);
  const float diagonal = box.diagonal();
  const float r = diagonal / 45;
  std::vector<Stroke> strokes;
  const Rgba8 red{210, 40, 40, 255};
  strokes.push_back({"sphere", solid_brush(paint::BrushShapeKind::sphere, r, red), {}, {red}});
  strokes.push_back({"cylinder", solid_brush(paint::BrushShapeKind::cylinder, 1.3f * r, {40, 80, 210, 255}), {}, {}});
  Stroke cone{"airbrush cone", solid_brush(paint::BrushShapeKind::cone, r, {240, 170, 20, 255}), {}, {}};
  cone.brush.shape.angle_deg = 25;
  cone.brush.shape.height = 4 * r;
  cone.brush.filter.kind = paint::FilterKind::distance;
  cone.brush.filter.falloff = paint::Falloff::smooth;
  strokes.push_back(cone);
  Stroke blend{"blend sphere", solid_brush(paint::BrushShapeKind::sphere, 1.5f * r, {40, 170, 60, 255}), {}, {}};
  blend.brush.filter.kind = paint::FilterKind::blend;
  blend.brush.filter.alpha = 0.5f;
  strokes.push_back(blend);
  Stroke distance{"distance sphere", solid_brush(paint::BrushShapeKind::sphere, 1.5f * r, {150, 50, 200, 255}), {}, {}};
  distance.brush.filter.kind = paint::FilterKind::distance;
  strokes.push_back(distance);
  Stroke gloss{"gloss (specular)", solid_brush(paint::BrushShapeKind::sphere, 1.5f * r, {255, 255, 255, 255}), {}, {}};
  gloss.brush.channels.color = false;
  gloss.brush.channels.specular = true;
  gloss.brush.channels.shininess = true;
  // A short pull: a bump a few samples high, its stretched edges split (longer than 1.5 mean edges).
  double edge_sum = 0;
  for (const Triangle& t : mesh.triangles) edge_sum += (mesh.positions[t[0]] - mesh.positions[t[1]]).norm();
  const float mean_edge = mesh.face_count() ? static_cast<float>(edge_sum / static_cast<double>(mesh.face_count())) : r;
  Stroke pull{"displacement (pull)", solid_brush(paint::BrushShapeKind::sphere, r, {}), {}, {}};
  pull.brush.filter.kind = paint::FilterKind::distance;
  pull.brush.filter.falloff = paint::Falloff::smooth;
  pull.brush.filter.alpha = 1.0f;
  // About the brush radius high in all: the quick run's faster stroke has a third of the samples.
  pull.brush.displace = paint::Displacement{options_.quick ? r / 3 : r / 9, 1, 1.5f * mean_edge};
  strokes.push_back(pull);
  // A checkerboard whose cells are smaller than the brush, so a stroke shows both colours, with refinement
  // under the brush so that the cells come out square rather than stair-stepped along the scan's edges.
  Stroke checker{"checkerboard texture", solid_brush(paint::BrushShapeKind::sphere, 1.3f * r, {}), {}, {}};
  checker.brush.refine = true;
  paint::SolidTextureOptions cells;
  cells.pattern = paint::SolidPattern::checker;
  cells.scale = 0.6f * r;
  cells.colors = kDemoTextureColors;
  checker.brush.source = std::make_shared<paint::SolidTexture>(cells);
  checker.exact_colors = {kDemoTextureColors[0], kDemoTextureColors[1]};
  strokes.push_back(checker);
  // Last and highest: the specular coefficient shows little on the head and ears.
  strokes.push_back(gloss);

  // Each stroke runs across the front (+z side) at its own height: rays straight down -z find the surface,
  // and the longest run of consecutive hits becomes the polyline. The airbrush hovers above the surface,
  // since its apex is the tip.
  const spatial::SurfaceQuery surface(mesh);
  const Vec3f extent = box.extent();
  const int columns = 60;
  const float spacing = 0.62f / static_cast<float>(std::max<std::size_t>(strokes.size() - 1, 1));
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const float y = box.min.y() + extent.y() * (0.17f + spacing * static_cast<float>(k));
    std::vector<Eigen::Vector3d> run, best;
    for (int i = 0; i <= columns; ++i) {
      const float x = box.min.x() + extent.x() * (0.1f + 0.8f * static_cast<float>(i) / columns);
      const Vec3f origin(x, y, box.max.z() + extent.z());
      const auto hit = surface.intersect(origin, Vec3f(0, 0, -1));
      if (hit) {
        const Triangle& t = mesh.triangles[hit->face];
        Vec3f n = face_normal_weighted(mesh, t).normalized();
        if (n.z() < 0) n = -n;
        const float standoff =
            strokes[k].brush.shape.kind == paint::BrushShapeKind::cone ? 0.5f * strokes[k].brush.shape.height : 0.0f;
        run.push_back((hit->point + standoff * n).cast<double>());
      }
      if (!hit || i == columns) {
        if (run.size() > best.size()) best = run;
        run.clear();
      }
    }
    strokes[k].points = best;
    // The displacement only runs over the middle half: a few samples, a bump rather than a wall.
    if (strokes[k].brush.displace && best.size() >= 8)
      strokes[k].points.assign(best.begin() + static_cast<std::ptrdiff_t>(best.size() / 4),
                               best.begin() + static_cast<std::ptrdiff_t>(3 * best.size() / 4));
  }
  std::erase_if(strokes, [](const Stroke& s) { return s.points.size() < 2; });
  return strokes;
}

void DemoSession::start_strokes() {
  strokes_ = plan_strokes();
  if (strokes_.empty()) return fail("found no surface to paint strokes on");
  TrackerSettings settings;
  settings.kind = TrackerKind::virtual_fastrak;
  settings.seed = options_.seed;  // the same hidden placement as the scan
  settings.inches_per_mesh_unit = tracker_.virtual_inches_per_mesh_unit().value_or(0.0);  // and size
  settings.reference_station = 2;
  settings.script.kind = tracking::HandScript::Kind::strokes;
  for (const Stroke& s : strokes_) settings.script.strokes.push_back(s.points);
  // 60 samples a second per station: 10 (quick) or 30 samples per inch of stroke.
  settings.script.stroke_speed_in_s = options_.quick ? 6.0 : 2.0;
  settings.script.max_tilt_deg = 10;
  if (!options_.quick) {
    // A slower move to watch in the window.
    settings.script.approach_s = 0.8;
    settings.script.lift_s = 0.6;
  }
  // Half way, while the stylus is lifted between two strokes, the object turns and shifts (its sensor with
  // it); the strokes after it are traced on the moved object.
  move_before_ = strokes_.size() / 2;
  try {
    if (!(settings.inches_per_mesh_unit > 0)) throw InvalidInput("the scan left no object size");
    stroke_starts_s_ = tracking::stroke_start_times_s(settings.script, settings.inches_per_mesh_unit);
  } catch (const std::exception& e) {
    return fail(std::string("cannot plan the strokes: ") + e.what());
  }
  tracking::ObjectMove move;
  move.start_s = stroke_starts_s_[move_before_] - settings.script.lift_s;
  move.duration_s = settings.script.lift_s + settings.script.approach_s;
  move.axis = Eigen::Vector3d(0.3, 1.0, 0.2);
  move.turn_deg = 40;
  move.shift_in = Eigen::Vector3d(2.0, -1.5, 1.0);
  settings.world.scripted_move = move;
  try {
    tracker_.start(settings, &painter_.document().mesh());
  } catch (const std::exception& e) {
    return fail(std::string("cannot restart the virtual Fastrak: ") + e.what());
  }
  script_end_seen_.reset();
  painter_.stylus().tracker_painting = true;
  stroke_index_ = -1;
  was_pressed_ = false;
  phase_ = Phase::painting;
  phase_started_ = std::chrono::steady_clock::now();
  status_ = "painting a stroke with each brush";
  painter_.messages().info("demo: " + status_);
}

void DemoSession::feed(std::span<const tracking::PoseSample> samples) {
  for (const tracking::PoseSample& s : samples) {
    // A press starts the next planned stroke: its brush goes on first.
    if (phase_ == Phase::painting && s.station == 1 && s.pressed && !was_pressed_ &&
        stroke_index_ + 1 < static_cast<int>(strokes_.size())) {
      ++stroke_index_;
      const auto k = static_cast<std::size_t>(stroke_index_);
      painter_.brushes().set_brush(strokes_[k].brush);
      report_.strokes.push_back(strokes_[k].name);
      status_ = "painting with the " + strokes_[k].name;
      if (k >= move_before_) status_ += " on the moved object";
      if (k == move_before_) report_.first_stroke_after_move = strokes_[k].name;
    }
    if (phase_ == Phase::painting && s.station == 1 && !s.pressed && was_pressed_ &&
        stroke_index_ + 1 == static_cast<int>(move_before_)) {
      status_ = "moving the object (a turn and a shift): its sensor on station 2 keeps the registration";
    }
    if (s.station == 1) was_pressed_ = s.pressed;
    painter_.stylus().tracker_samples(std::span<const tracking::PoseSample>(&s, 1));
    last_fed_received_ = std::max(last_fed_received_, s.received);
  }
}

bool DemoSession::fed_whole_script() {
  // The device's script clock runs ahead of the samples still queued (a slow frame leaves many): the
  // script is over for the demo once a sample that arrived after its end has been fed.
  if (!tracker_.virtual_script_finished()) return false;
  if (!script_end_seen_) script_end_seen_ = std::chrono::steady_clock::now();
  return last_fed_received_ > *script_end_seen_;
}

void DemoSession::record_truth() {
  const tracking::VirtualWorld* world = tracker_.virtual_world();
  if (!world || stroke_starts_s_.size() != strokes_.size() + 1) return;
  // The placement the registration found (the object had not moved during the scan).
  const Similarity before_move = world->mesh_from_tracker();
  const Aabb box = bounds(painter_.document().mesh());
  const Eigen::Vector3d centre = (0.5 * (box.min + box.max)).cast<double>();
  const Similarity start = world->tracker_from_mesh(0.0), end = world->tracker_from_mesh(world->script_duration_s());
  report_.object_turn_deg = start.rotation.angularDistance(end.rotation) * 180.0 / std::numbers::pi;
  report_.object_shift_in = (end.apply(centre) - start.apply(centre)).norm();
  report_.stroke_truth.clear();
  for (std::size_t k = 0; k < strokes_.size(); ++k) {
    DemoStrokeTruth truth;
    truth.name = strokes_[k].name;
    truth.after_move = k >= move_before_;
    truth.radius = strokes_[k].brush.shape.radius;
    truth.colors = strokes_[k].exact_colors;
    std::vector<double> offsets;
    const double from = stroke_starts_s_[k], to = stroke_starts_s_[k + 1];
    for (int i = 0;; ++i) {
      const double t = from + i / 480.0;
      if (t >= to) break;
      const tracking::HandState hand = world->hand(t);
      if (!hand.pressed) continue;
      const Eigen::Vector3d tip = world->tracker_from_mesh(t).inverse().apply(hand.tip);
      truth.tips.push_back(tip);
      offsets.push_back((before_move.apply(hand.tip) - tip).norm());
    }
    if (!offsets.empty()) {
      std::nth_element(offsets.begin(), offsets.begin() + static_cast<std::ptrdiff_t>(offsets.size() / 2), offsets.end());
      truth.unreferenced_offset = offsets[offsets.size() / 2];
    }
    report_.stroke_truth.push_back(std::move(truth));
  }
}

void DemoSession::mouse_stroke_step() {
  // A mouse stroke across the middle of the view from the side (+x), like a user without a tracker.
  constexpr int kSteps = 30;
  const int w = painter_.view().width, h = painter_.view().height;
  if (mouse_step_ == 0) {
    painter_.view().camera.azimuth_deg = 90;
    painter_.view().camera.elevation_deg = 10;
    painter_.document().end_stroke();
    paint::Brush b =
        solid_brush(paint::BrushShapeKind::sphere, bounds(painter_.document().mesh()).diagonal() / 40, {20, 20, 20, 255});
    painter_.brushes().set_brush(b);
    report_.strokes.push_back("mouse sphere");
  }
  const float x = w * (0.35f + 0.3f * static_cast<float>(mouse_step_) / kSteps);
  const float y = h * 0.5f;
  if (mouse_step_ == 0) {
    painter_.tools().mouse_move(x, y);
    painter_.tools().mouse_button(MouseButton::left, true, x, y, 0);
  } else {
    painter_.tools().mouse_move(x, y);
  }
  if (++mouse_step_ > kSteps) {
    painter_.tools().mouse_button(MouseButton::left, false, x, y, 0);
    phase_ = Phase::finished;
    status_ = "done: the stylus and the mouse are yours";
    painter_.messages().info("demo: " + status_);
  }
}

bool DemoSession::step() {
  const auto samples = tracker_.poll();
  if (phase_ != Phase::start) feed(samples);
  const auto now = std::chrono::steady_clock::now();
  const double phase_s = std::chrono::duration<double>(now - phase_started_).count();
  if (painter_.last_frame().upload.bytes > 0 && !painter_.last_frame().upload.full) {
    report_.partial_upload_bytes += painter_.last_frame().upload.bytes;
  }
  ++report_.frames;
  switch (phase_) {
    case Phase::start:
      start_scan();
      break;
    case Phase::scanning:
      if (tracker_.status() == tracking::SourceStatus::failed) return fail(tracker_.status_line()), false;
      if (fed_whole_script()) {
        phase_ = Phase::registering;
        status_ = "registering automatically";
      } else if (phase_s > 120) {
        fail("the scan did not finish in 2 minutes");
      }
      break;
    case Phase::registering:
      register_samples();
      break;
    case Phase::painting:
      if (tracker_.status() == tracking::SourceStatus::failed) return fail(tracker_.status_line()), false;
      if (fed_whole_script() && !was_pressed_) {
        record_truth();
        painter_.document().end_stroke();
        phase_ = Phase::mouse;
      } else if (phase_s > 180) {
        fail("the strokes did not finish in 3 minutes");
      }
      break;
    case Phase::mouse:
      mouse_stroke_step();
      break;
    case Phase::finished:
    case Phase::failed:
      return false;
  }
  if (phase_ == Phase::finished || phase_ == Phase::failed) {
    report_.samples_painted = painter_.document().total_samples_painted();
    const Mesh& mesh = painter_.document().mesh();
    report_.vertices_painted = 0;
    report_.vertices_added = mesh.vertex_count() - std::min(mesh.vertex_count(), start_positions_.size());
    report_.vertices_moved = 0;
    for (std::size_t v = 0; v < std::min(mesh.vertex_count(), start_positions_.size()); ++v)
      report_.vertices_moved += mesh.positions[v] != start_positions_[v];
    report_.texture_colors = kDemoTextureColors;
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      const bool color_changed = v < start_colors_.size() && mesh.colors[v] != start_colors_[v];
      // A mesh without coefficients starts from the defaults the renderer shows.
      const Material start = v < start_materials_.size() ? start_materials_[v] : kDefaultMaterial;
      const bool material_changed = mesh.has_materials() && mesh.materials[v] != start;
      report_.vertices_painted += color_changed || material_changed;
    }
    return false;
  }
  return true;
}

void print_report(const DemoReport& report, std::ostream& out) {
  if (report.registration) {
    out << "registered " << report.registration_samples << " virtual Fastrak samples automatically ("
        << report.registration->method << ", rms " << report.registration->rms << " in); error against the hidden "
        << "placement " << report.registration_error << " mesh units (" << 100 * report.registration_error_relative
        << "% of the diagonal)\n";
  }
  if (!report.first_stroke_after_move.empty()) {
    out << "moved the object before the " << report.first_stroke_after_move << " stroke: a " << report.object_turn_deg
        << " degree turn and a " << report.object_shift_in
        << " in shift, painted on through its sensor (station 2) with the same registration\n";
  }
  out << "painted " << report.strokes.size() << " strokes:";
  for (const std::string& s : report.strokes) out << " [" << s << "]";
  out << "\n"
      << report.samples_painted << " paint samples changed " << report.vertices_painted << " vertices; "
      << report.partial_upload_bytes << " bytes uploaded in partial frames ("
      << (report.samples_painted ? report.partial_upload_bytes / report.samples_painted : 0) << " per sample) over "
      << report.frames << " frames\n";
  if (report.vertices_added || report.vertices_moved)
    out << "the displacement moved " << report.vertices_moved << " vertices; splitting edges (stretched by the "
        << "displacement, or refined under the checkerboard) added " << report.vertices_added << " vertices\n";
  for (const auto& f : report.files) out << "wrote " << f.string() << "\n";
}

std::filesystem::path demo_project_path(const DemoOptions& options) {
  return options.output_dir / (options.mesh.stem().string() + "-demo.scanpaint");
}

HeadlessRenderer make_headless_renderer() {
  HeadlessRenderer r;
  try {
    r.context = std::make_unique<render::HeadlessContext>();
    r.renderer = std::make_unique<render::GlRenderer>(render::GlRendererOptions{.offscreen = true});
  } catch (const render::GlError& e) {
    r.unavailable = e.what();
    r.renderer.reset();
    r.context.reset();
    r.renderer = std::make_unique<render::NullRenderer>();
  }
  return r;
}

DemoReport run_headless_demo(const DemoOptions& options, std::ostream& out) {
  HeadlessRenderer headless = make_headless_renderer();
  std::unique_ptr<render::HeadlessContext>& context = headless.context;
  std::unique_ptr<render::Renderer>& renderer = headless.renderer;
  if (context) {
    out << "headless OpenGL: " << renderer->description() << " via " << context->description() << "\n";
  } else {
    out << "no headless OpenGL (" << headless.unavailable << "): painting without renders\n";
  }
  Painter painter(*renderer);
  painter.view().set_viewport(options.width, options.height);
  // A fresh project each run, in the output directory (made once the mesh has been read).
  const std::filesystem::path project = demo_project_path(options);
  if (!painter.document().create_project(options.mesh, project))
    throw IoError(options.mesh, painter.messages().last_error()->text);
  TrackerSession tracker;
  DemoSession demo(painter, tracker, options);
  out << "demo: " << options.mesh.string() << ", " << painter.document().mesh().vertex_count() << " vertices\n";
  std::string last_status;
  while (demo.step()) {
    if (demo.status() != last_status) {
      last_status = demo.status();
      out << "demo: " << last_status << "\n" << std::flush;
    }
    painter.draw_frame();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  tracker.stop();
  if (demo.phase() == DemoSession::Phase::failed) throw InvalidInput("demo failed: " + demo.failure());
  painter.draw_frame();

  DemoReport& report = demo.report();
  std::filesystem::create_directories(options.output_dir);
  const std::string stem = options.mesh.stem().string() + "-painted";
  for (const char* ext : {".ply", ".glb"}) {
    const auto path = options.output_dir / (stem + ext);
    if (!painter.document().export_mesh(path)) throw IoError(path, painter.messages().last_error()->text);
    report.files.push_back(path);
  }
  if (!painter.document().save()) throw IoError(project, painter.messages().last_error()->text);
  report.files.push_back(project);
  if (context) {
    render::SnapshotOptions snapshot;
    snapshot.width = options.width;
    snapshot.height = options.height;
    snapshot.elevation_deg = 10;
    for (int i = 0; i < 4; ++i) {
      snapshot.azimuth_deg = 90.0f * static_cast<float>(i);
      char name[32];
      std::snprintf(name, sizeof name, "-az%03d.png", 90 * i);
      const auto path = options.output_dir / (stem + name);
      render::write_png(render::render_snapshot(*renderer, painter.document().mesh(), snapshot), path);
      report.files.push_back(path);
    }
    write_demo_projector(painter, options, out, report);
  }
  print_report(report, out);
  return report;
}

}  // namespace scanpaint::app
