#include "app/projector_output.h"

#include <algorithm>

#include "io/mesh_io.h"

namespace scanpaint::app {

namespace {

Similarity similarity_of(const tracking::RigidPose& pose) {
  Similarity s;
  s.rotation = pose.orientation;
  s.translation = pose.position;
  return s;
}

}  // namespace

ProjectorOutput::ProjectorOutput(Document& document, const StylusInput& stylus, MessageLog& messages)
    : document_(document), stylus_(stylus), messages_(messages) {
  document_.add_observer(this);
  if (document_.has_mesh()) document_opened(document_);
}

ProjectorOutput::~ProjectorOutput() { document_.remove_observer(this); }

bool ProjectorOutput::load(const std::filesystem::path& path) {
  try {
    set_record(projector::read_projector(path));
  } catch (const std::exception& e) {
    messages_.error(std::string("projector: ") + e.what());
    return false;
  }
  messages_.info("projector: " + path.string() + " (" + std::to_string(record_->model.width) + "x" +
                 std::to_string(record_->model.height) + ")");
  return true;
}

void ProjectorOutput::set_record(projector::ProjectorRecord record) {
  record_ = std::move(record);
  ++generation_;
  if (has_mesh_ && !own_ready_) {
    find_own_colors();
    recolor_all();
  }
}

void ProjectorOutput::set_color_options(const projector::ProjectorColorOptions& options) {
  options_ = options;
  recolor_all();
}

void ProjectorOutput::document_opened(Document&) {
  own_ready_ = false;
  own_.clear();
  if (document_.has_mesh()) {
    own_ = document_.mesh().colors;  // until find_own_colors reads the scan's
    if (own_.empty()) own_.assign(document_.mesh().vertex_count(), kDefaultColor);
  }
  rebuild();
  if (record_) find_own_colors();
  recolor_all();
}

void ProjectorOutput::find_own_colors() {
  // The object's own colour: the scan's when its file is still as imported (the project may hold paint
  // already), else the colours as the project opened. Read once, when a calibration is there to use it.
  own_ready_ = true;
  const session::Session* session = document_.session();
  if (!session || session->project().mesh_source.empty()) return;
  try {
    if (!session::source_unchanged(session->project())) {
      messages_.info("projector: the project's mesh file has changed or gone; the object's own colours are taken as the project opened");
      return;
    }
    const Mesh source = io::read_mesh(session->project().mesh_source);
    if (source.vertex_count() > mesh_.vertex_count()) return;
    own_ = source.colors;
    if (own_.empty()) own_.assign(source.vertex_count(), kDefaultColor);
  } catch (const std::exception& e) {
    messages_.warning(std::string("projector: the object's own colours are taken as the project opened: ") + e.what());
  }
}

void ProjectorOutput::document_closing(Document&) {
  has_mesh_ = false;
  mesh_ = Mesh{};
  own_.clear();
  own_ready_ = false;
}

void ProjectorOutput::rebuild() {
  has_mesh_ = document_.has_mesh();
  mesh_ = Mesh{};
  if (!has_mesh_) return;
  const Mesh& source = document_.mesh();
  mesh_.positions = source.positions;
  mesh_.triangles = source.triangles;
  mesh_.colors.assign(mesh_.positions.size(), kDefaultColor);
  recolor_all();
}

void ProjectorOutput::recolor_all() {
  if (!has_mesh_) return;
  const Mesh& source = document_.mesh();
  if (source.has_colors()) {
    projector::projector_colors(source.colors, own_, options_, mesh_.colors);
  } else {
    const std::vector<Rgba8> white(mesh_.colors.size(), kDefaultColor);
    projector::projector_colors(white, own_, options_, mesh_.colors);
  }
  sync_.mark_all();
}

void ProjectorOutput::mesh_changed(Document&, const paint::ChangeSet* changes) {
  if (!has_mesh_) return;
  const Mesh& source = document_.mesh();
  if (!changes || changes->topology || source.vertex_count() != mesh_.vertex_count() || !source.has_colors()) {
    rebuild();
    return;
  }
  const Rgba8 white = kDefaultColor;
  for (const std::uint32_t v : changes->vertices) {
    if (v >= mesh_.vertex_count()) continue;
    const Rgba8 own = v < own_.size() ? own_[v] : white;
    projector::ProjectorColorOptions options = options_;
    if (v >= own_.size()) options.content = projector::ProjectorContent::whole_model;
    mesh_.colors[v] = projector::projector_color(source.colors[v], own, options);
    if (changes->geometry) mesh_.positions[v] = source.positions[v];
  }
  std::uint32_t attributes = render::attribute::kColors;
  if (changes->geometry) attributes |= render::attribute::kPositions;
  sync_.mark_vertices(changes->vertices, attributes);
}

render::FrameUpload ProjectorOutput::flush(render::Renderer& renderer) {
  if (!has_mesh_) return {};
  return sync_.flush(renderer, mesh_);
}

std::optional<ProjectorPlacement> ProjectorOutput::placement(std::chrono::steady_clock::time_point display) {
  const RegistrationWizard* wizard = document_.wizard();
  if (!has_mesh_ || !wizard || !wizard->has_alignment()) return std::nullopt;
  ProjectorPlacement out;
  const Similarity& registration = wizard->mesh_from_tracker();
  const paint::LivePath& live = stylus_.live_path();
  if (!live.config().reference_station) {
    out.mesh_from_tracker = registration;
    return out;
  }
  const tracking::ObjectReference* reference = live.object_reference();
  const std::optional<tracking::PoseSample>& latest = stylus_.latest_reference_sample();
  if (!reference || !reference->anchor() || !latest) return std::nullopt;
  tracking::PoseSample now = *latest;
  if (predict) {
    const double horizon_s = std::chrono::duration<double>(display - latest->received).count() + std::max(0.0, device_latency_s);
    now = prediction_.predict(*latest, horizon_s);
    if (now.status & tracking::pose_status::kPredicted)
      out.horizon_ms = 1000.0 * std::clamp(horizon_s, 0.0, prediction_.config().max_horizon_s);
  }
  // mesh ← anchored = A ∘ R_now⁻¹ (tracker now).
  out.mesh_from_tracker =
      registration * similarity_of(*reference->anchor()) * similarity_of(tracking::RigidPose::of(now).inverse());
  return out;
}

}  // namespace scanpaint::app
