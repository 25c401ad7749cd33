#include "app/document.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "core/errors.h"
#include "curves/network.h"
#include "curves/network_file.h"
#include "io/mesh_io.h"
#include "session/hash.h"

namespace scanpaint::app {

namespace {

float document_mean_edge_length(const Mesh& mesh) {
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

bool is_project_file(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".scanpaint";
}

// A mesh the canvas can paint, checked before any project file is written for it.
void check_paintable(const Mesh& mesh, const std::filesystem::path& name) {
  mesh.validate();
  if (mesh.face_count() == 0) throw InvalidInput(name.string() + " has no triangles to paint");
}

std::string clock_time(std::int64_t unix_ns) {
  if (unix_ns <= 0) return "?";
  const std::time_t t = static_cast<std::time_t>(unix_ns / 1000000000);
  std::tm tm{};
  localtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &tm);
  return text;
}

}  // namespace

Document::Document(MessageLog& messages) : messages_(messages) {}

Document::~Document() {
  // Observers are not told: they may be gone already (see DocumentObserver).
  picker_.reset();
  wizard_.reset();
  session_.reset();
}

void Document::add_observer(DocumentObserver* observer) {
  if (observer && std::find(observers_.begin(), observers_.end(), observer) == observers_.end())
    observers_.push_back(observer);
}

void Document::remove_observer(DocumentObserver* observer) {
  observers_.erase(std::remove(observers_.begin(), observers_.end(), observer), observers_.end());
}

void Document::close() {
  if (!session_) return;
  for (DocumentObserver* o : observers_) o->document_closing(*this);
  loose_brush_ = session_->canvas().brush();
  // The curve tool refers to the picker, the picker and wizard to the session's mesh: they go first.
  reset_curves();
  picker_.reset();
  wizard_.reset();
  session_.reset();
  mesh_ = nullptr;
}

template <typename F>
bool Document::guarded(const char* what, F&& action) {
  try {
    action();
    return true;
  } catch (const std::exception& e) {
    messages_.error(std::string(what) + ": " + e.what());
    return false;
  }
}

std::filesystem::path Document::state_dir() {
  if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "scanpaint" / "projects";
  const char* home = std::getenv("HOME");
  if (!home || !*home) throw IoError("~/.local/state", "no HOME or XDG_STATE_HOME to keep the project in");
  return std::filesystem::path(home) / ".local" / "state" / "scanpaint" / "projects";
}

std::filesystem::path Document::project_path_for(const std::filesystem::path& mesh_path) {
  std::filesystem::path dir = mesh_path.parent_path();
  if (dir.empty()) dir = ".";
  std::filesystem::path beside = dir / mesh_path.filename();
  beside.replace_extension(".scanpaint");
  if (access(dir.c_str(), W_OK) == 0) return beside;
  // Not ours to write (a system directory, a read-only mount): a per-user place, named after the mesh and
  // its full path so that two meshes of the same name do not share a project.
  std::error_code error;
  const std::string full = std::filesystem::absolute(mesh_path, error).lexically_normal().string();
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx",
                static_cast<unsigned long long>(session::hash64(full.data(), full.size())));
  return state_dir() / (mesh_path.stem().string() + "-" + std::string(hash, 8) + ".scanpaint");
}

bool Document::open(const std::filesystem::path& path, const Progress* progress) {
  if (is_project_file(path)) return open_project(path, progress);
  std::filesystem::path project;
  if (!guarded("open", [&] { project = project_path_for(path); })) return false;
  std::error_code error;
  if (std::filesystem::exists(project, error)) {
    messages_.info("a project for " + path.filename().string() + " already exists: opening " + project.string() +
                   " rather than replacing it (File > Export writes the painted mesh)");
    return open_project(project, progress);
  }
  return create_project(path, project, progress);
}

bool Document::open_project(const std::filesystem::path& project, const Progress* progress) {
  // Two sessions must never write one journal.
  std::error_code same_error;
  if (session_ && std::filesystem::equivalent(project, path_, same_error)) {
    messages_.info(project.string() + " is open already");
    return true;
  }
  std::optional<session::JournalReplay> journal;
  try {
    journal = session::inspect_journal(project);
  } catch (const IoError&) {
    // Not a journal: opening sets it aside and says so.
  }
  if (journal && (journal->change_records > 0 || journal->settings_records > 0 || journal->curve_records > 0)) {
    std::string summary =
        std::to_string(journal->groups) + " strokes or edits (" + std::to_string(journal->change_records) + " changes";
    if (journal->curve_records > 0) summary += ", " + std::to_string(journal->curve_records) + " curve changes";
    if (journal->settings_records > 0) summary += ", and brush, registration or tracker settings";
    summary += ")";
    if (journal->last_change_unix_ns > 0) summary += " painted until " + clock_time(journal->last_change_unix_ns);
    summary += " were not saved";
    if (!journal->clean())
      summary +=
          "; the journal's last " + std::to_string(journal->dropped_bytes) + " bytes are damaged and will be dropped";
    messages_.warning(project.filename().string() + ": " + summary + ": replay them or set them aside");
    offer_ = RecoveryOffer{project, std::move(*journal), std::move(summary)};
    return true;
  }
  return open_session(project, session::Recovery::replay, progress);
}

bool Document::recover(session::Recovery choice, const Progress* progress) {
  if (!offer_) return false;
  const std::filesystem::path project = offer_->project;
  offer_.reset();
  return open_session(project, choice, progress);
}

bool Document::open_session(const std::filesystem::path& project, session::Recovery recovery,
                            const Progress* progress) {
  std::unique_ptr<session::Session> session;
  session::SessionOptions options = session_options;
  options.recovery = recovery;
  options.canvas.progress = progress;
  if (!guarded("open", [&] {
        session = std::make_unique<session::Session>(project, options);
        check_paintable(session->mesh(), project);
      }))
    return false;
  return adopt(std::move(session), progress);
}

bool Document::create_project(const std::filesystem::path& mesh_path, const std::filesystem::path& project,
                              const Progress* progress) {
  session::Project p;
  if (!guarded("open", [&] {
        p = session::new_project(mesh_path);
        if (weld_on_open) io::weld_by_position(p.mesh);
        check_paintable(p.mesh, mesh_path);
      }))
    return false;
  return create_session(std::move(p), project, progress);
}

bool Document::set_mesh(Mesh mesh, const std::filesystem::path& name, const Progress* progress) {
  session::Project p;
  std::filesystem::path project;
  if (!guarded("open", [&] {
        check_paintable(mesh, name);
        project = project_path_for(name);
        std::error_code error;
        for (int i = 2; std::filesystem::exists(project, error); ++i) {
          project.replace_filename(name.stem().string() + "-" + std::to_string(i) + ".scanpaint");
          if (i > 1000) throw IoError(project, "no free project name");
        }
        p = session::new_project(std::move(mesh), name);
      }))
    return false;
  return create_session(std::move(p), project, progress);
}

bool Document::create_session(session::Project project, const std::filesystem::path& path,
                              const Progress* progress) {
  // A new project starts with the current brush, sized for the mesh, saved in it.
  paint::Brush brush = this->brush();
  size_brush_for(brush, bounds(project.mesh).diagonal());
  project.brushes = {brush};
  project.active_brush = 0;
  std::unique_ptr<session::Session> session;
  session::SessionOptions options = session_options;
  options.canvas.progress = progress;
  if (!guarded("open", [&] {
        if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
        session = session::Session::create(std::move(project), path, options);
      }))
    return false;
  messages_.info("new project " + path.string());
  return adopt(std::move(session), progress);
}

bool Document::adopt(std::unique_ptr<session::Session> session, const Progress* progress) {
  std::unique_ptr<spatial::SurfaceQuery> picker;
  if (!guarded("open", [&] {
        report(progress, "picking index", 0.0);
        picker = std::make_unique<spatial::SurfaceQuery>(session->mesh());
        report(progress, "picking index", 1.0);
      }))
    return false;
  close();
  offer_.reset();
  session_ = std::move(session);
  mesh_ = &session_->mesh();
  picker_ = std::move(picker);
  wizard_ = std::make_unique<RegistrationWizard>(*mesh_);
  path_ = session_->path();
  ++generation_;
  const session::RecoveryReport& recovery = session_->recovery();
  modified_ = recovery.replayed;
  mesh_units = mesh_->units;
  if (const auto& r = session_->project().registration) {
    wizard_->set_record(*r);
    tracker_units = r->tracker_units;
    if (r->mesh_units != LengthUnit::unknown) mesh_units = r->mesh_units;
  }
  mean_edge_ = document_mean_edge_length(*mesh_);
  samples_since_take_ = 0;
  total_samples_ = 0;
  reset_curves();
  if (curve_mode_ || !session_->curves().curves.empty()) ensure_curve_tool();
  for (DocumentObserver* o : observers_) o->document_opened(*this);
  messages_.info("opened " + path_.string() + ": " + std::to_string(mesh_->vertex_count()) + " vertices, " +
                 std::to_string(mesh_->face_count()) + " triangles");
  if (recovery.journal_found) {
    if (recovery.replayed) {
      messages_.info(recovery.message + " (Ctrl+S keeps them in the project)");
    } else {
      messages_.warning(recovery.message);
    }
  }
  if (!session::source_unchanged(session_->project()) && session_->project().mesh_source_hash != 0)
    messages_.info("the project's mesh source " + session_->project().mesh_source.string() +
                   " has changed or moved since the project was made; the project keeps its own copy");
  return true;
}

std::filesystem::path Document::default_export_path() const {
  std::filesystem::path out = path_;
  out.replace_extension(".ply");
  return out;
}

void Document::close_strokes() {
  for (DocumentObserver* o : observers_) o->strokes_closed(*this);
}

bool Document::save() {
  if (!session_) {
    messages_.error("save: no project is open");
    return false;
  }
  if (!guarded("save", [&] {
        try {
          session_->save();
        } catch (const IoError& e) {
          throw IoError(path_, std::string(e.what()) +
                                   " (nothing is lost: the journal beside the project still holds every change)");
        }
      }))
    return false;
  close_strokes();
  modified_ = false;
  messages_.info("saved " + path_.string());
  return true;
}

bool Document::export_mesh(const std::filesystem::path& path) {
  if (!session_) {
    messages_.error("export: no mesh is open");
    return false;
  }
  if (!guarded("export", [&] {
        const io::MeshFormat format = io::format_from_extension(path);
        if (format != io::MeshFormat::ply && format != io::MeshFormat::glb && format != io::MeshFormat::threemf &&
            format != io::MeshFormat::vrml && format != io::MeshFormat::stl)
          throw InvalidInput(path.string() +
                             ": the painter exports .ply or .glb (they keep colours and coefficients), or for "
                             "printing .3mf, .wrl (colour) and .stl (geometry only)");
        end_stroke();
        io::write_mesh(*mesh_, path);
      }))
    return false;
  const io::MeshFormat format = io::format_from_extension(path);
  if (format == io::MeshFormat::stl) {
    messages_.info("exported " + path.string() + " for printing: geometry only, no colour");
  } else if (format == io::MeshFormat::threemf || format == io::MeshFormat::vrml) {
    messages_.info("exported " + path.string() + " for printing: colour kept, coefficients not");
  } else {
    messages_.info("exported " + path.string());
  }
  return true;
}

bool Document::discard_changes() {
  if (!session_) return false;
  const std::filesystem::path journal = session::journal_path(path_);
  close();
  path_.clear();
  modified_ = false;
  std::error_code error;
  if (!std::filesystem::exists(journal, error)) return true;
  const auto seconds =
      std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::filesystem::path target = journal;
  target += ".set-aside-" + std::to_string(seconds);
  std::filesystem::rename(journal, target, error);
  if (error) {
    messages_.error("discard: cannot set the journal aside (" + error.message() +
                    "); its changes will be offered again");
    return false;
  }
  messages_.info("discarded the unsaved changes; the journal was moved to " + target.string());
  return true;
}

bool Document::drop_files(std::span<const std::filesystem::path> paths, const Progress* progress) {
  if (paths.empty()) return false;
  if (paths.size() > 1) messages_.warning("several files dropped: opening " + paths.front().string());
  return open(paths.front(), progress);
}

const session::TrackerSettings* Document::project_tracker() const {
  return session_ ? &session_->project().tracker : nullptr;
}

bool Document::set_project_tracker(const session::TrackerSettings& settings) {
  if (!session_) return false;
  session::Project& project = session_->project();
  const session::TrackerSettings before = project.tracker;
  project.tracker = settings;
  if (!guarded("tracker settings", [&] { session::encode_settings(project); })) {
    project.tracker = before;  // refused, so that saving the project still works
    return false;
  }
  settings_changed();
  return true;
}

void Document::set_view_up_axis(const std::string& name) {
  if (!session_) return;
  session::ViewSettings& view = session_->project().view;
  if (view.up_axis == name) return;
  view.up_axis = name;
  settings_changed();
}

void Document::settings_changed() {
  if (!session_) return;
  modified_ = true;
  guarded("journal", [&] { session_->settings_changed(); });
}

void Document::registration_changed() {
  if (!session_ || !wizard_ || !wizard_->has_alignment()) return;
  registration::RegistrationRecord record = wizard_->record().value_or(registration::RegistrationRecord{});
  if (!wizard_->record()) {
    record.mesh_from_tracker = wizard_->mesh_from_tracker();
    record.method = "hand";
  }
  record.tracker_units = tracker_units;
  record.mesh_units = mesh_units;
  session_->project().registration = std::move(record);
  settings_changed();
}

const paint::Brush& Document::brush() const { return session_ ? session_->canvas().brush() : loose_brush_; }

void Document::set_brush(const paint::Brush& brush) {
  if (!session_) {
    paint::validate_brush(brush);
    loose_brush_ = brush;
    return;
  }
  try {
    session_->set_brush(brush);  // journals the brush with the project's settings
  } catch (const IoError&) {
    modified_ = true;  // the canvas took the brush; only its journal record failed
    throw;
  }
  modified_ = true;
}

template <typename F>
bool Document::mesh_change(const char* what, F&& call) {
  try {
    const paint::ChangeSet& changes = call();
    if (changes.empty()) return true;
    modified_ = true;
    if (changes.topology) {
      picker_ = std::make_unique<spatial::SurfaceQuery>(*mesh_);
      mean_edge_ = document_mean_edge_length(*mesh_);
      curves_after_topology_change();  // the curve tool referred to the old picker
    } else if (changes.geometry) {
      picker_->refit();
      if (curve_tool_) ++curves_revision_;  // the curves moved with the surface
    }
    for (DocumentObserver* o : observers_) o->mesh_changed(*this, &changes);
    return true;
  } catch (const IoError& e) {
    // The session applied the change but could not journal it: show it (all of the mesh, since what it
    // touched is not known here) and say that it is not yet protected.
    modified_ = true;
    if (picker_) picker_->refit();
    for (DocumentObserver* o : observers_) o->mesh_changed(*this, nullptr);
    messages_.error(std::string(what) + ": " + e.what() +
                    " (the change is applied but not protected by the journal; save the project)");
    return false;
  } catch (const std::exception& e) {
    messages_.error(std::string(what) + ": " + e.what());
    return false;
  }
}

bool Document::paint(const paint::BrushPose& pose) {
  if (!session_) {
    messages_.error("paint: open a mesh first");
    return false;
  }
  if (curve_mode_) return trace(pose);
  const bool ok = mesh_change("paint", [&]() -> const paint::ChangeSet& { return session_->paint(pose); });
  ++samples_since_take_;
  ++total_samples_;
  return ok;
}

void Document::end_stroke() {
  close_strokes();
  end_trace();
  if (session_) guarded("journal", [&] { session_->end_stroke(); });
}

bool Document::undo() {
  if (!can_undo()) return false;
  close_strokes();
  return mesh_change("undo", [&]() -> const paint::ChangeSet& { return session_->undo(); });
}

bool Document::redo() {
  if (!can_redo()) return false;
  close_strokes();
  return mesh_change("redo", [&]() -> const paint::ChangeSet& { return session_->redo(); });
}

bool Document::wizard_rough() {
  return wizard_ && guarded("rough alignment", [&] {
           wizard_->rough_align();
           registration_changed();
         });
}

bool Document::wizard_horn() {
  return wizard_ && guarded("Horn alignment", [&] {
           wizard_->horn_align();
           registration_changed();
         });
}

bool Document::wizard_icp() {
  return wizard_ && guarded("ICP", [&] {
           wizard_->run_icp();
           registration_changed();
           messages_.info("ICP: rms " + std::to_string(wizard_->record()->rms) + " " +
                          std::string(to_string(tracker_units)) + ", inliers " +
                          std::to_string(wizard_->record()->inlier_fraction));
         });
}

bool Document::wizard_auto(std::optional<double> mesh_units_per_tracker_unit) {
  return wizard_ && guarded("automatic alignment", [&] {
           std::optional<double> scale;
           const auto tracker_m = metres_per_unit(tracker_units);
           const auto mesh_m = metres_per_unit(mesh_units);
           if (tracker_m && mesh_m) scale = *tracker_m / *mesh_m;
           if (!scale) scale = mesh_units_per_tracker_unit;
           if (!scale)
             throw InvalidInput("the mesh's units are unknown: set them, or give the object's size, or pick pairs");
           wizard_->run_auto(*scale);
           registration_changed();
           const registration::RegistrationRecord& r = *wizard_->record();
           messages_.info("automatic alignment: rms " + std::to_string(r.rms) + ", confidence " +
                          std::to_string(r.confidence.value_or(0)));
           for (const std::string& w : r.warnings) messages_.warning(w);
         });
}

bool Document::wizard_accept_ambiguous() {
  return wizard_ && guarded("accept ambiguous alignment", [&] {
           wizard_->accept_ambiguous();
           registration_changed();
           const registration::RegistrationRecord& r = *wizard_->record();
           messages_.warning("accepted an ambiguous automatic alignment (confidence " +
                             std::to_string(r.confidence.value_or(0)) + "): check it, or add pairs and align again");
           messages_.info("automatic alignment: rms " + std::to_string(r.rms));
         });
}

bool Document::wizard_save(const std::filesystem::path& path) {
  return wizard_ && guarded("save registration", [&] {
           wizard_->save(path, tracker_units, mesh_units);
           messages_.info("saved registration " + path.string());
         });
}

bool Document::wizard_load(const std::filesystem::path& path) {
  return wizard_ && guarded("load registration", [&] {
           wizard_->load(path);
           tracker_units = wizard_->record()->tracker_units;
           if (wizard_->record()->mesh_units != LengthUnit::unknown) mesh_units = wizard_->record()->mesh_units;
           registration_changed();
           messages_.info("loaded registration " + path.string());
         });
}

bool Document::set_registration(const Similarity& mesh_from_tracker) {
  return wizard_ && guarded("registration", [&] {
           const Similarity& m = mesh_from_tracker;
           if (!(std::isfinite(m.scale) && m.scale > 0) || !m.translation.allFinite() ||
               !m.rotation.coeffs().allFinite() || std::abs(m.rotation.norm() - 1.0) > 1e-6)
             throw InvalidInput("mesh_from_tracker is not a similarity (positive scale, unit rotation, finite)");
           registration::RegistrationRecord record;
           record.mesh_from_tracker = mesh_from_tracker;
           record.method = "set";
           record.tracker_units = tracker_units;
           record.mesh_units = mesh_units;
           wizard_->set_record(std::move(record));
           registration_changed();
         });
}

// ---- Curves (the curve tool).

void Document::reset_curves() {
  curve_tool_.reset();
  curve_topology_.reset();
  patches_.reset();
  ++curves_revision_;
}

curves::CurveToolOptions Document::effective_curve_options() const {
  curves::CurveToolOptions o = curve_options;
  const float diagonal = bounds(*mesh_).diagonal();
  if (!(o.trace.max_distance > 0)) o.trace.max_distance = 0.02f * diagonal;
  if (o.snap_radius < 0) o.snap_radius = 0.02f * diagonal;
  return o;
}

bool Document::ensure_curve_tool() {
  if (curve_tool_) return true;
  if (!session_ || !picker_) return false;
  return guarded("curve tool", [&] {
    auto topology = std::make_unique<Topology>(build_topology(*mesh_));
    const session::CurveHistory& saved = session_->curves();
    curves::CurveNetwork network(mesh_->vertex_count());
    for (const session::CurveChain& chain : saved.curves) network.add_curve_exact(chain, topology->vertex_vertices);
    auto tool = std::make_unique<curves::CurveTool>(*mesh_, *topology, *picker_, effective_curve_options(),
                                                    std::move(network));
    tool->set_history(saved.undo, saved.redo);
    curve_topology_ = std::move(topology);
    curve_tool_ = std::move(tool);
    update_patches();
  });
}

void Document::update_patches() {
  ++curves_revision_;
  patches_.reset();
  if (!curve_tool_ || curve_tool_->network().empty()) return;
  guarded("patches", [&] {
    patches_ = curves::label_patches(*mesh_, *curve_topology_, curve_tool_->network());
  });
}

void Document::set_curve_mode(bool on) {
  if (on == curve_mode_) return;
  end_stroke();  // the paint stroke or the curve in progress ends in the mode it began
  curve_mode_ = on;
  if (on) ensure_curve_tool();
}

const curves::CurveNetwork* Document::curve_network() const {
  return curve_tool_ ? &curve_tool_->network() : nullptr;
}

const std::vector<Vec3f>* Document::curve_in_progress() const {
  return curve_tool_ && !curve_tool_->current_stroke().empty() ? &curve_tool_->current_stroke() : nullptr;
}

bool Document::trace(const paint::BrushPose& pose) {
  if (!ensure_curve_tool()) return false;
  if (!curve_tool_->paint(pose)) {
    messages_.error("trace: the pose is not finite");
    return false;
  }
  return true;
}

void Document::end_trace() {
  if (!curve_tool_ || curve_tool_->current_stroke().empty()) return;
  const std::size_t before = curve_tool_->undo_steps().size();
  guarded("trace", [&] { curve_tool_->end_stroke(); });
  if (curve_tool_->undo_steps().size() == before) return;  // nothing traced (off the surface, or snapped away)
  modified_ = true;
  guarded("journal", [&] { session_->curves_stroke(curve_tool_->undo_steps().back()); });
  update_patches();
}

bool Document::curve_undo() {
  if (!curve_tool_) return false;
  end_trace();
  if (!curve_tool_->undo()) return false;
  modified_ = true;
  guarded("journal", [&] { session_->curves_undo(); });
  update_patches();
  return true;
}

bool Document::curve_redo() {
  if (!curve_tool_) return false;
  end_trace();
  if (!curve_tool_->redo()) return false;
  modified_ = true;
  guarded("journal", [&] { session_->curves_redo(); });
  update_patches();
  return true;
}

bool Document::export_curves(const std::filesystem::path& path) {
  end_trace();
  if (!curve_tool_ || curve_tool_->network().empty()) {
    messages_.error("export curves: there are no curves (trace some with the curve tool)");
    return false;
  }
  if (!guarded("export curves", [&] {
        const curves::CurveNetwork& network = curve_tool_->network();
        curves::write_curves_file(network, *mesh_, network.graph(), {}, path);
      }))
    return false;
  messages_.info("exported " + std::to_string(curve_tool_->network().curves().size()) + " curves to " + path.string());
  return true;
}

void Document::curves_after_topology_change() {
  if (!curve_tool_) return;
  std::vector<session::CurveChain> before;
  for (const curves::Curve& c : curve_tool_->network().curves()) before.push_back(c.vertices);
  std::vector<curves::CurveTool::StrokeCurves> undo = curve_tool_->undo_steps();
  const bool had_redo = curve_tool_->can_redo();
  curve_tool_.reset();
  curve_topology_.reset();
  guarded("curves", [&] {
    auto topology = std::make_unique<Topology>(build_topology(*mesh_));
    std::vector<session::CurveChain> after =
        curves::rethread_chains(before, *mesh_, topology->vertex_vertices, 4.0 * mean_edge_);
    curves::CurveNetwork network(mesh_->vertex_count());
    for (const session::CurveChain& chain : after) network.add_curve_exact(chain, topology->vertex_vertices);
    curve_topology_ = std::move(topology);
    curve_tool_ = std::make_unique<curves::CurveTool>(*mesh_, *curve_topology_, *picker_, effective_curve_options(),
                                                      std::move(network));
    if (after == before && !had_redo) {
      // No curve crossed a changed edge: the network and its undo steps stand (redo steps might not).
      curve_tool_->set_history(std::move(undo), {});
      return;
    }
    // The network is journaled whole; the curve undo history starts afresh from here.
    session_->curves_replace(std::move(after));
  });
  update_patches();
}

}  // namespace scanpaint::app
