#include "app/painter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/errors.h"
#include "io/byte_sink.h"
#include "render/overlay_shapes.h"
#include "render/snapshot.h"

namespace scanpaint::app {

namespace {

constexpr std::uint32_t kPaintAttributes = render::attribute::kColors | render::attribute::kMaterials;

}  // namespace

Painter::Painter(render::Renderer& renderer) : renderer_(renderer) { document_.add_observer(this); }

Painter::~Painter() { document_.remove_observer(this); }

void Painter::document_opened(Document& document) {
  sync_.mark_all();
  view_.camera.up = render::parse_up_axis(document.session()->project().view.up_axis).value_or(render::UpAxis::pos_y);
  tools_.frame_mesh();
}

void Painter::mesh_changed(Document&, const paint::ChangeSet* changes) {
  if (!changes || changes->topology) {
    sync_.mark_all();
    return;
  }
  std::uint32_t attributes = kPaintAttributes;
  if (changes->geometry) attributes |= render::attribute::kPositions | render::attribute::kNormals;
  sync_.mark_vertices(changes->vertices, attributes);
}

std::optional<tracking::PoseSample> Painter::tracker_sample_at(float x_px, float y_px, bool pressed) const {
  if (!document_.has_mesh()) return std::nullopt;
  return stylus_.sample_at(tools_.mouse_pose(x_px, y_px), pressed);
}

void Painter::set_up_axis(render::UpAxis axis) {
  view_.camera.up = axis;
  document_.set_view_up_axis(std::string(render::up_axis_name(axis)));
}

float Painter::mean_edge_pixels() const { return document_.mean_edge() * view_.pixels_per_unit(); }

render::FrameDesc Painter::frame_desc() const {
  render::FrameDesc frame = render::frame_for(view_.camera, view_.width, view_.height);
  frame.wireframe = view_.wireframe;
  return frame;
}

namespace {

// A colour per patch label, hues spread by the golden angle; translucent so that the paint shows through.
Rgba8 painter_patch_color(std::uint32_t label) {
  const float hue = std::fmod(static_cast<float>(label) * 0.618034f, 1.0f) * 6.0f;
  const float x = 1.0f - std::abs(std::fmod(hue, 2.0f) - 1.0f);
  float r = 0, g = 0, b = 0;
  switch (static_cast<int>(hue)) {
    case 0: r = 1, g = x; break;
    case 1: r = x, g = 1; break;
    case 2: g = 1, b = x; break;
    case 3: g = x, b = 1; break;
    case 4: r = x, b = 1; break;
    default: r = 1, b = x; break;
  }
  const auto byte = [](float v) { return static_cast<std::uint8_t>(std::lround(60.0f + 195.0f * v)); };
  return {byte(r), byte(g), byte(b), 90};
}

// How far curves and patches are drawn off the surface along its normals, so that the depth test does not
// hide them in the triangles they lie on: a fifth of the mean edge.
float painter_curve_lift(const Document& document) { return 0.2f * document.mean_edge(); }

Vec3f painter_lifted(const Mesh& mesh, std::uint32_t v, float lift) {
  return mesh.has_normals() ? Vec3f(mesh.positions[v] + lift * mesh.normals[v]) : mesh.positions[v];
}

}  // namespace

void Painter::build_patch_tint() {
  patch_tint_.clear();
  patch_tint_revision_ = document_.curves_revision();
  patch_tint_generation_ = document_.generation();
  const curves::PatchLabels* labels = document_.patches();
  if (!labels || labels->count < 2) return;
  const Mesh& mesh = document_.mesh();
  if (mesh.face_count() > kMaxPatchTintFaces || labels->face_patch.size() != mesh.face_count()) return;
  const float lift = painter_curve_lift(document_);
  patch_tint_.reserve(3 * mesh.face_count());
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const Rgba8 c = painter_patch_color(labels->face_patch[f]);
    for (const std::uint32_t v : mesh.triangles[f]) patch_tint_.push_back({painter_lifted(mesh, v, lift), c});
  }
}

void Painter::add_curves_to_overlay() {
  const curves::CurveNetwork* network = document_.curve_network();
  if (!network) return;
  if (view_.show_patches) {
    if (patch_tint_revision_ != document_.curves_revision() || patch_tint_generation_ != document_.generation())
      build_patch_tint();
    overlay_.triangles.insert(overlay_.triangles.end(), patch_tint_.begin(), patch_tint_.end());
  }
  if (!view_.show_curves) return;
  const Mesh& mesh = document_.mesh();
  const float lift = painter_curve_lift(document_);
  const Rgba8 curve_colour{255, 140, 0, 255};
  for (const curves::Curve& c : network->curves())
    for (std::size_t i = 1; i < c.vertices.size(); ++i)
      render::add_line(overlay_, painter_lifted(mesh, c.vertices[i - 1], lift), painter_lifted(mesh, c.vertices[i], lift), curve_colour);
  if (const std::vector<Vec3f>* stroke = document_.curve_in_progress())
    for (std::size_t i = 1; i < stroke->size(); ++i)
      render::add_line(overlay_, (*stroke)[i - 1], (*stroke)[i], Rgba8{255, 240, 80, 255});
}

void Painter::build_overlay() {
  overlay_.clear();
  if (!document_.has_mesh()) return;
  const float diagonal = bounds(document_.mesh()).diagonal();
  const RegistrationWizard* wizard = document_.wizard();
  if (wizard && view_.show_samples) {
    if (wizard->has_alignment()) {
      const auto points = wizard->samples_in_mesh();
      const auto colors = wizard->sample_colors();
      for (std::size_t i = 0; i < points.size(); ++i) render::add_cross(overlay_, points[i], diagonal / 150, colors[i]);
    }
    for (const registration::CorrespondencePair& p : wizard->pairs())
      render::add_cross(overlay_, p.mesh.cast<float>(), diagonal / 40, {0, 220, 255, 255});
    if (const auto& m = wizard->pending_mesh_point())
      render::add_cross(overlay_, m->cast<float>(), diagonal / 30, {255, 230, 0, 255});
  }
  add_curves_to_overlay();
  const std::optional<paint::BrushPose>& stylus_pose = stylus_.stylus_pose();
  if (stylus_pose)
    render::add_stylus(overlay_, stylus_pose->tip, stylus_pose->direction(), diagonal / 4, {230, 230, 230, 255});
  const std::optional<paint::BrushPose>& pose = stylus_pose ? stylus_pose : tools_.hover_pose();
  if (const auto plane = brushes_.image_plane()) {
    // The image's outline on its plane, a cross at its centre and a tick along its normal.
    const Eigen::Matrix3f r = plane->rotation.normalized().toRotationMatrix();
    const Vec3f hx = 0.5f * plane->width * r.col(0), hy = 0.5f * plane->height * r.col(1);
    const Vec3f o = plane->origin;
    const Rgba8 c{255, 120, 220, 255};
    const Vec3f corners[4] = {o - hx - hy, o + hx - hy, o + hx + hy, o - hx + hy};
    for (int i = 0; i < 4; ++i) render::add_line(overlay_, corners[i], corners[(i + 1) % 4], c);
    const float arm = 0.1f * std::min(plane->width, plane->height);
    render::add_line(overlay_, o - arm * r.col(0), o + arm * r.col(0), c);
    render::add_line(overlay_, o - arm * r.col(1), o + arm * r.col(1), c);
    render::add_line(overlay_, o, o + arm * r.col(2), c);
  }
  if (view_.show_brush && pose && tools_.tool() == Tool::paint) {
    Rgba8 c = brushes_.brush_color().value_or(Rgba8{255, 255, 0, 255});
    c.a = 255;
    const Vec3f d = pose->direction();
    const paint::BrushShape& s = brushes_.brush().shape;
    switch (s.kind) {
      case paint::BrushShapeKind::sphere:
        render::add_wire_sphere(overlay_, pose->tip, s.radius, c);
        break;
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
  const auto start = std::chrono::steady_clock::now();
  if (!frame_records_.empty())
    frame_records_.back().ms = std::chrono::duration<double, std::milli>(start - last_frame_start_).count();
  last_frame_start_ = start;
  const std::uint64_t frames_before = renderer_.counters().frames;
  try {
    if (document_.has_mesh()) frame_stats_.upload = sync_.flush(renderer_, document_.mesh());
    build_overlay();
    const std::uint64_t overlay_before = renderer_.counters().overlay_bytes;
    renderer_.draw(frame_desc(), overlay_);
    frame_stats_.overlay_bytes = renderer_.counters().overlay_bytes - overlay_before;
  } catch (const std::exception& e) {
    messages_.error(std::string("draw: ") + e.what());
  }
  if (renderer_.counters().frames != frames_before) {
    FrameRecord record;
    record.draw_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    record.kind = renderer_.counters().last_kind;
    record.triangles = renderer_.counters().last_triangles;
    if (frame_records_.size() >= kMaxFrameRecords) {
      frame_records_.erase(frame_records_.begin(), frame_records_.begin() + kMaxFrameRecords / 2);
      frame_records_dropped_ += kMaxFrameRecords / 2;
    }
    frame_records_.push_back(record);
  }
  frame_stats_.samples_painted = document_.take_samples_painted();
  return frame_stats_;
}

bool Painter::write_frame_stats(const std::filesystem::path& path) {
  if (!frame_records_.empty())
    frame_records_.back().ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - last_frame_start_).count();
  std::string json = "{\"frames\": [";
  std::size_t lazy = 0;
  char line[160];
  for (std::size_t i = 0; i < frame_records_.size(); ++i) {
    const FrameRecord& r = frame_records_[i];
    const bool is_lazy = r.kind == render::FrameKind::lazy;
    lazy += is_lazy ? 1 : 0;
    std::snprintf(line, sizeof line, "%s\n  {\"ms\": %.3f, \"draw_ms\": %.3f, \"kind\": \"%s\", \"triangles\": %llu}",
                  i ? "," : "", r.ms, r.draw_ms, is_lazy ? "lazy" : "full",
                  static_cast<unsigned long long>(r.triangles));
    json += line;
  }
  std::snprintf(line, sizeof line, "%s],\n \"count\": %zu, \"full\": %zu, \"lazy\": %zu, \"dropped\": %zu}\n",
                frame_records_.empty() ? "" : "\n ", frame_records_.size(), frame_records_.size() - lazy, lazy,
                frame_records_dropped_);
  json += line;
  try {
    io::write_file_atomically(path, json);
  } catch (const std::exception& e) {
    messages_.error(std::string("stats: ") + e.what());
    return false;
  }
  frame_records_.clear();
  frame_records_dropped_ = 0;
  return true;
}

}  // namespace scanpaint::app
