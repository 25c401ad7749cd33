#include "app/painter.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "render/overlay_shapes.h"
#include "render/snapshot.h"

namespace scanpaint::app {

const char* to_string(Tool tool) {
  switch (tool) {
    case Tool::paint: return "paint";
    case Tool::eyedropper: return "eyedropper";
    case Tool::pick_pair: return "pick pair";
    case Tool::move_samples: return "move samples";
  }
  return "?";
}

namespace {

float mean_edge_length(const Mesh& mesh) {
  double sum = 0;
  std::size_t n = 0;
  for (const Triangle& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) {
      sum += (mesh.positions[t[i]] - mesh.positions[t[(i + 1) % 3]]).norm();
      ++n;
    }
  return n ? static_cast<float>(sum / static_cast<double>(n)) : 0.0f;
}

// The brush sized for a mesh of this diagonal: radius a fiftieth of it, as BRUSH.json defaults.
void size_brush_for(paint::Brush& brush, float diagonal) {
  const float r = diagonal > 0 ? diagonal / 50.0f : 1.0f;
  brush.shape.radius = r;
  brush.shape.length = 2 * r;
  brush.shape.height = 3 * r;
}

constexpr std::uint32_t kPaintAttributes = render::attribute::kColors | render::attribute::kMaterials;

}  // namespace

Painter::Painter(render::Renderer& renderer) : renderer_(renderer) {}

Painter::~Painter() {
  // The canvas, picker and wizard refer to the mesh: they go first.
  canvas_.reset();
  picker_.reset();
  wizard_.reset();
}

template <typename F>
bool Painter::guarded(const char* what, F&& action) {
  try {
    action();
    return true;
  } catch (const std::exception& e) {
    messages_.error(std::string(what) + ": " + e.what());
    return false;
  }
}

bool Painter::open(const std::filesystem::path& path, const Progress* progress) {
  std::unique_ptr<Mesh> mesh;
  ReadOptions options;
  options.progress = progress;
  if (!guarded("open", [&] { mesh = std::make_unique<Mesh>(read_mesh(path, options)); })) return false;
  return adopt(std::move(mesh), path, progress);
}

bool Painter::set_mesh(Mesh mesh, const std::filesystem::path& name, const Progress* progress) {
  return adopt(std::make_unique<Mesh>(std::move(mesh)), name, progress);
}

bool Painter::adopt(std::unique_ptr<Mesh> mesh, const std::filesystem::path& path, const Progress* progress) {
  paint::Brush brush = brush_;
  size_brush_for(brush, bounds(*mesh).diagonal());
  std::unique_ptr<paint::Canvas> canvas;
  std::unique_ptr<SurfaceQuery> picker;
  const bool ok = guarded("open", [&] {
    mesh->validate();
    if (mesh->face_count() == 0) throw InvalidInput(path.string() + " has no triangles to paint");
    paint::CanvasOptions canvas_options;
    canvas_options.progress = progress;
    canvas = std::make_unique<paint::Canvas>(*mesh, brush, canvas_options);  // gives colours and normals
    report(progress, "picking index", 0.0);
    picker = std::make_unique<SurfaceQuery>(*mesh);
    report(progress, "picking index", 1.0);
  });
  if (!ok) return false;
  canvas_.reset();
  picker_.reset();
  wizard_.reset();
  mesh_ = std::move(mesh);
  canvas_ = std::move(canvas);
  picker_ = std::move(picker);
  wizard_ = std::make_unique<RegistrationWizard>(*mesh_);
  brush_ = brush;
  path_ = path;
  modified_ = false;
  mesh_units = mesh_->units;
  mean_edge_ = mean_edge_length(*mesh_);
  mouse_painting_ = false;
  tracker_stroke_ = false;
  hover_pose_.reset();
  stylus_pose_.reset();
  total_samples_ = 0;
  sync_.mark_all();
  frame_mesh();
  messages_.info("opened " + path.string() + ": " + std::to_string(mesh_->vertex_count()) + " vertices, " +
                 std::to_string(mesh_->face_count()) + " triangles");
  return true;
}

std::filesystem::path Painter::default_save_path() const {
  const std::string ext = path_.extension().string();
  std::string lower(ext.size(), ' ');
  std::transform(ext.begin(), ext.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower == ".ply" || lower == ".glb") return path_;
  std::filesystem::path out = path_;
  out.replace_extension(".ply");
  return out;
}

bool Painter::save_as(const std::filesystem::path& path) {
  if (!mesh_) {
    messages_.error("save: no mesh is open");
    return false;
  }
  if (!guarded("save", [&] {
        const MeshFormat format = format_from_extension(path);
        if (format != MeshFormat::ply && format != MeshFormat::glb)
          throw InvalidInput(path.string() + ": the painter saves .ply or .glb (they keep colours and coefficients)");
        if (canvas_) canvas_->end_stroke();
        write_mesh(*mesh_, path);
      }))
    return false;
  path_ = path;
  modified_ = false;
  messages_.info("saved " + path.string());
  return true;
}

bool Painter::save() { return save_as(default_save_path()); }

bool Painter::drop_files(std::span<const std::filesystem::path> paths, const Progress* progress) {
  if (paths.empty()) return false;
  if (paths.size() > 1) messages_.warning("several files dropped: opening " + paths.front().string());
  return open(paths.front(), progress);
}

bool Painter::set_brush(const paint::Brush& brush) {
  return guarded("brush", [&] {
    if (canvas_) {
      canvas_->set_brush(brush);
    } else {
      paint::validate_brush(brush);
    }
    brush_ = brush;
  });
}

std::optional<Rgba8> Painter::brush_color() const {
  if (const auto* solid = dynamic_cast<const paint::SolidColor*>(brush_.source.get())) return solid->color();
  return std::nullopt;
}

bool Painter::set_brush_color(Rgba8 color) {
  paint::Brush b = brush_;
  b.source = std::make_shared<paint::SolidColor>(color);
  return set_brush(b);
}

bool Painter::scale_brush(float factor) {
  paint::Brush b = brush_;
  b.shape.radius *= factor;
  b.shape.length *= factor;
  b.shape.height *= factor;
  return set_brush(b);
}

std::optional<RayHit> Painter::hit_at(float x_px, float y_px) const {
  if (!picker_) return std::nullopt;
  const render::Ray ray = camera_.pick_ray(x_px, y_px, width_, height_);
  return picker_->intersect(ray.origin, ray.direction);
}

std::optional<Rgba8> Painter::color_under(float x_px, float y_px) const {
  const auto hit = hit_at(x_px, y_px);
  if (!hit || !mesh_->has_colors()) return std::nullopt;
  const Triangle& t = mesh_->triangles[hit->face];
  const float w[3] = {1 - hit->u - hit->v, hit->u, hit->v};
  float rgba[4] = {0, 0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const Rgba8 c = mesh_->colors[t[i]];
    rgba[0] += w[i] * c.r;
    rgba[1] += w[i] * c.g;
    rgba[2] += w[i] * c.b;
    rgba[3] += w[i] * c.a;
  }
  auto byte = [](float x) { return static_cast<std::uint8_t>(std::clamp(std::lround(x), 0L, 255L)); };
  return Rgba8{byte(rgba[0]), byte(rgba[1]), byte(rgba[2]), byte(rgba[3])};
}

std::optional<paint::BrushPose> Painter::mouse_pose(float x_px, float y_px) const {
  const auto hit = hit_at(x_px, y_px);
  if (!hit) return std::nullopt;
  const render::Ray ray = camera_.pick_ray(x_px, y_px, width_, height_);
  Vec3f tip = hit->point;
  // The cone's apex is the tip: hold it off the surface so that the cone's body meets it, like an airbrush.
  if (brush_.shape.kind == paint::BrushShapeKind::cone) tip -= 0.5f * brush_.shape.height * ray.direction;
  return paint::BrushPose::pointing(tip, ray.direction);
}

void Painter::apply_changes(const paint::ChangeSet& changes, std::uint32_t attributes) {
  if (changes.empty()) return;
  modified_ = true;
  if (changes.topology) {
    sync_.mark_all();
    picker_ = std::make_unique<SurfaceQuery>(*mesh_);
    mean_edge_ = mean_edge_length(*mesh_);
    return;
  }
  if (changes.geometry) {
    attributes |= render::attribute::kPositions | render::attribute::kNormals;
    picker_->refit();
  }
  sync_.mark_vertices(changes.vertices, attributes);
}

bool Painter::paint_pose(const paint::BrushPose& pose) {
  if (!canvas_) {
    messages_.error("paint: open a mesh first");
    return false;
  }
  return guarded("paint", [&] {
    const paint::ChangeSet& changes = canvas_->paint(pose);
    apply_changes(changes, kPaintAttributes);
    ++samples_since_frame_;
    ++total_samples_;
  });
}

void Painter::end_stroke() {
  mouse_painting_ = false;
  tracker_stroke_ = false;
  if (canvas_) canvas_->end_stroke();
}

bool Painter::undo() {
  if (!canvas_ || !canvas_->can_undo()) return false;
  mouse_painting_ = false;
  return guarded("undo", [&] { apply_changes(canvas_->undo(), kPaintAttributes); });
}

bool Painter::redo() {
  if (!canvas_ || !canvas_->can_redo()) return false;
  mouse_painting_ = false;
  return guarded("redo", [&] { apply_changes(canvas_->redo(), kPaintAttributes); });
}

void Painter::set_viewport(int width_px, int height_px) {
  width_ = std::max(width_px, 1);
  height_ = std::max(height_px, 1);
}

void Painter::set_tool(Tool tool) {
  if (mouse_painting_) end_stroke();
  tool_ = tool;
}

void Painter::press_tool(float x, float y, int modifiers) {
  if (!mesh_) return;
  if (tool_ == Tool::eyedropper || (modifiers & modifier::kAlt)) {
    if (const auto c = color_under(x, y)) {
      set_brush_color(*c);
    }
    return;
  }
  switch (tool_) {
    case Tool::paint:
      if (const auto pose = mouse_pose(x, y)) {
        canvas_->begin_stroke();
        mouse_painting_ = paint_pose(*pose);
      }
      break;
    case Tool::pick_pair: pick_pair_at(x, y); break;
    case Tool::move_samples:
    case Tool::eyedropper: break;
  }
}

void Painter::mouse_button(MouseButton button, bool pressed, float x_px, float y_px, int modifiers) {
  mouse_x_ = x_px;
  mouse_y_ = y_px;
  drag_modifiers_ = modifiers;
  switch (button) {
    case MouseButton::left:
      left_down_ = pressed;
      if (pressed) {
        press_tool(x_px, y_px, modifiers);
      } else if (mouse_painting_) {
        end_stroke();
      }
      break;
    case MouseButton::right: right_down_ = pressed; break;
    case MouseButton::middle: middle_down_ = pressed; break;
  }
}

void Painter::mouse_move(float x_px, float y_px) {
  const float dx = x_px - mouse_x_, dy = y_px - mouse_y_;
  mouse_x_ = x_px;
  mouse_y_ = y_px;
  if (right_down_) {
    if (drag_modifiers_ & modifier::kShift) {
      camera_.pan(dx, dy, height_);
    } else {
      camera_.orbit(dx, dy);
    }
  }
  if (middle_down_) camera_.pan(dx, dy, height_);
  hover_pose_ = mesh_ ? mouse_pose(x_px, y_px) : std::nullopt;
  if (!left_down_ || !mesh_) return;
  if (tool_ == Tool::paint && !(drag_modifiers_ & modifier::kAlt)) {
    if (hover_pose_) {
      mouse_painting_ = paint_pose(*hover_pose_);
    } else if (mouse_painting_) {
      // Off the mesh: the stroke ends here rather than sweeping a line through the air to where it returns.
      end_stroke();
    }
  } else if (tool_ == Tool::move_samples && wizard_) {
    const Eigen::Matrix4f view = camera_.view();
    const Vec3d right = view.block<1, 3>(0, 0).transpose().cast<double>();
    const Vec3d up = view.block<1, 3>(1, 0).transpose().cast<double>();
    guarded("move samples", [&] {
      if (drag_modifiers_ & modifier::kShift) {
        constexpr double kRadPerPx = 0.5 * std::numbers::pi / 180.0;
        const Eigen::Quaterniond turn = Eigen::Quaterniond(Eigen::AngleAxisd(dx * kRadPerPx, up)) *
                                        Eigen::Quaterniond(Eigen::AngleAxisd(dy * kRadPerPx, right));
        wizard_->rotate(turn.normalized());
      } else {
        const double units_per_px = 1.0 / camera_.pixels_per_unit_at_target(height_);
        wizard_->translate(units_per_px * (dx * right - dy * up));
      }
    });
  }
}

void Painter::scroll(float steps) { camera_.zoom(steps); }

void Painter::key(Key key, int modifiers) {
  const bool control = modifiers & modifier::kControl;
  const bool shift = modifiers & modifier::kShift;
  switch (key) {
    case Key::z:
      if (control) shift ? redo() : undo();
      break;
    case Key::y:
      if (control) redo();
      break;
    case Key::s:
      if (control) save();
      break;
    case Key::o:
      if (control) open_dialog_requested = true;
      break;
    case Key::w:
      if (!control) wireframe = !wireframe;
      break;
    case Key::f:
      if (!control) frame_mesh();
      break;
    case Key::left_bracket: scale_brush(1.0f / 1.25f); break;
    case Key::right_bracket: scale_brush(1.25f); break;
    case Key::escape: set_tool(Tool::paint); break;
    case Key::other: break;
  }
}

void Painter::tracker_samples(std::span<const tracking::PoseSample> samples) {
  if (!mesh_ || !wizard_) return;
  for (const tracking::PoseSample& sample : samples) {
    if (sample.station != 1) continue;
    const bool pressed = sample.pressed;
    const bool released = tracker_pressed_ && !pressed;
    tracker_pressed_ = pressed;
    const WizardStep step = wizard_->step();
    if (step == WizardStep::collect && pressed) wizard_->add_sample(sample.position);
    if (step == WizardStep::pairs) {
      // The tracker side of a pair: the mean of the positions while the button was held (the tip rests on
      // the object, so averaging takes out the tracker's noise).
      if (pressed) {
        press_sum_ += sample.position;
        ++press_count_;
      } else if (released && press_count_ > 0) {
        wizard_->touch_tracker_point(press_sum_ / static_cast<double>(press_count_));
        press_sum_.setZero();
        press_count_ = 0;
      }
    }
    if (!wizard_->has_alignment()) continue;
    const Similarity& m = wizard_->mesh_from_tracker();
    const Vec3f tip = m.apply(sample.position).cast<float>();
    const Eigen::Quaternionf orientation = (m.rotation * sample.orientation).normalized().cast<float>();
    if (!tip.allFinite() || !orientation.coeffs().allFinite()) continue;
    stylus_pose_ = paint::BrushPose{tip, orientation};
    if (tracker_painting && step == WizardStep::done) {
      if (pressed) {
        if (!tracker_stroke_) canvas_->begin_stroke();
        tracker_stroke_ = paint_pose(*stylus_pose_);
      } else if (released && tracker_stroke_) {
        end_stroke();
      }
    }
  }
}

bool Painter::pick_pair_at(float x_px, float y_px) {
  if (!wizard_) return false;
  const auto hit = hit_at(x_px, y_px);
  if (!hit) {
    messages_.warning("pick a pair: the cursor is not over the mesh");
    return false;
  }
  wizard_->pick_mesh_point(hit->point.cast<double>());
  return true;
}

bool Painter::wizard_rough() { return wizard_ && guarded("rough alignment", [&] { wizard_->rough_align(); }); }
bool Painter::wizard_horn() { return wizard_ && guarded("Horn alignment", [&] { wizard_->horn_align(); }); }
bool Painter::wizard_icp() {
  return wizard_ && guarded("ICP", [&] {
           wizard_->run_icp();
           messages_.info("ICP: rms " + std::to_string(wizard_->record()->rms) + " " +
                          std::string(to_string(tracker_units)) + ", inliers " +
                          std::to_string(wizard_->record()->inlier_fraction));
         });
}

bool Painter::wizard_auto(std::optional<double> mesh_units_per_tracker_unit) {
  return wizard_ && guarded("automatic alignment", [&] {
           std::optional<double> scale;
           const auto tracker_m = metres_per_unit(tracker_units);
           const auto mesh_m = metres_per_unit(mesh_units);
           if (tracker_m && mesh_m) scale = *tracker_m / *mesh_m;
           if (!scale) scale = mesh_units_per_tracker_unit;
           if (!scale)
             throw InvalidInput("the mesh's units are unknown: set them, or give the object's size, or pick pairs");
           wizard_->run_auto(*scale);
           const RegistrationRecord& r = *wizard_->record();
           messages_.info("automatic alignment: rms " + std::to_string(r.rms) + ", confidence " +
                          std::to_string(r.confidence.value_or(0)));
           for (const std::string& w : r.warnings) messages_.warning(w);
         });
}

bool Painter::wizard_save(const std::filesystem::path& path) {
  return wizard_ && guarded("save registration", [&] {
           wizard_->save(path, tracker_units, mesh_units);
           messages_.info("saved registration " + path.string());
         });
}

bool Painter::wizard_load(const std::filesystem::path& path) {
  return wizard_ && guarded("load registration", [&] {
           wizard_->load(path);
           messages_.info("loaded registration " + path.string());
         });
}

void Painter::frame_mesh() {
  if (mesh_) camera_.frame(bounds(*mesh_));
}

float Painter::mean_edge_pixels() const { return mean_edge_ * camera_.pixels_per_unit_at_target(height_); }

render::FrameDesc Painter::frame_desc() const {
  render::FrameDesc frame = render::frame_for(camera_, width_, height_);
  frame.wireframe = wireframe;
  return frame;
}

void Painter::build_overlay() {
  overlay_.clear();
  if (!mesh_) return;
  const float diagonal = bounds(*mesh_).diagonal();
  if (wizard_ && show_samples) {
    if (wizard_->has_alignment()) {
      const auto points = wizard_->samples_in_mesh();
      const auto colors = wizard_->sample_colors();
      for (std::size_t i = 0; i < points.size(); ++i) render::add_cross(overlay_, points[i], diagonal / 150, colors[i]);
    }
    for (const CorrespondencePair& p : wizard_->pairs())
      render::add_cross(overlay_, p.mesh.cast<float>(), diagonal / 40, {0, 220, 255, 255});
    if (const auto& m = wizard_->pending_mesh_point())
      render::add_cross(overlay_, m->cast<float>(), diagonal / 30, {255, 230, 0, 255});
  }
  if (stylus_pose_) render::add_stylus(overlay_, stylus_pose_->tip, stylus_pose_->direction(), diagonal / 4, {230, 230, 230, 255});
  const std::optional<paint::BrushPose>& pose = stylus_pose_ ? stylus_pose_ : hover_pose_;
  if (show_brush && pose && tool_ == Tool::paint) {
    Rgba8 c = brush_color().value_or(Rgba8{255, 255, 0, 255});
    c.a = 255;
    const Vec3f d = pose->direction();
    const paint::BrushShape& s = brush_.shape;
    switch (s.kind) {
      case paint::BrushShapeKind::sphere: render::add_wire_sphere(overlay_, pose->tip, s.radius, c); break;
      case paint::BrushShapeKind::cylinder:
        render::add_wire_cylinder(overlay_, pose->tip - 0.5f * s.length * d, d, s.radius, s.length, c);
        break;
      case paint::BrushShapeKind::cone:
        render::add_wire_cone(overlay_, pose->tip, d, s.angle_deg * std::numbers::pi_v<float> / 180.0f, s.height, c);
        break;
    }
  }
}

const FrameStats& Painter::draw_frame(double frame_ms) {
  frame_stats_ = {};
  frame_stats_.frame_ms = frame_ms;
  guarded("draw", [&] {
    if (mesh_) frame_stats_.upload = sync_.flush(renderer_, *mesh_);
    build_overlay();
    const std::uint64_t overlay_before = renderer_.counters().overlay_bytes;
    renderer_.draw(frame_desc(), overlay_);
    frame_stats_.overlay_bytes = renderer_.counters().overlay_bytes - overlay_before;
  });
  frame_stats_.samples_painted = samples_since_frame_;
  samples_since_frame_ = 0;
  return frame_stats_;
}

}  // namespace scanpaint::app
