#include "session/session.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "core/errors.h"
#include "io/mapped_file.h"
#include "session/hash.h"

namespace scanpaint::session {
namespace {

std::string clock_time(std::int64_t unix_ns) {
  const std::time_t t = static_cast<std::time_t>(unix_ns / 1000000000);
  std::tm tm{};
  localtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &tm);
  return text;
}

std::filesystem::path set_aside(const std::filesystem::path& journal) {
  const auto seconds =
      std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::filesystem::path target = journal;
  target += ".set-aside-" + std::to_string(seconds);
  std::error_code error;
  std::filesystem::rename(journal, target, error);
  if (error) throw IoError(journal, "cannot set the journal aside: " + error.message());
  return target;
}

paint::Brush default_brush(const Mesh& mesh) {
  paint::Brush brush;
  const float diagonal = bounds(mesh).diagonal();
  brush.shape.radius = diagonal > 0 && std::isfinite(diagonal) ? diagonal / 50.0f : 1.0f;
  return brush;
}

}  // namespace

std::filesystem::path journal_path(const std::filesystem::path& project_path) {
  std::filesystem::path p = project_path;
  p += ".journal";
  return p;
}

std::optional<JournalReplay> inspect_journal(const std::filesystem::path& project_path) {
  const auto path = journal_path(project_path);
  std::error_code error;
  if (!std::filesystem::exists(path, error)) return std::nullopt;
  const io::MappedFile file(path);
  return scan_journal(file.bytes(), path);
}

Session::Session(const std::filesystem::path& project_path, const SessionOptions& options)
    : path_(project_path), options_(options), project_(load_project(project_path)) {
  curves_.curves = project_.curves;
  saved_ = JournalBase::of(project_.id, project_.mesh);
  const auto jpath = journal_path(path_);
  std::error_code error;
  std::optional<std::uint64_t> resume_at;
  paint::UndoHistory history(options_.canvas.undo_budget_bytes);  // rebuilt by recovery
  if (std::filesystem::exists(jpath, error)) {
    std::optional<JournalReplay> scanned;
    std::string unreadable;
    {
      const io::MappedFile file(jpath);
      try {
        scanned = scan_journal(file.bytes(), jpath);
      } catch (const IoError& e) {
        unreadable = e.what();
      }
      if (scanned && (scanned->header.base_mesh_hash != saved_.mesh_hash || scanned->header.project_id != project_.id))
        unreadable =
            "it was written for another save of the project (its changes are in the saved file or lost "
            "with a newer save)";
      // Settings alone (a registration, a brush) are worth recovering too.
      if (scanned && unreadable.empty() &&
          (scanned->change_records > 0 || scanned->settings_records > 0 || scanned->curve_records > 0)) {
        recovery_.journal_found = true;
        if (options.recovery == Recovery::replay) {
          ReplayOptions replay_options;
          replay_options.history = &history;
          curves_.curves = project_.curves;
          replay_options.curves = &curves_;
          recovery_.journal = replay_journal(file.bytes(), jpath, project_.mesh, replay_options);
          recovery_.replayed = true;
          resume_at = recovery_.journal.good_bytes;
          recovery_.message = "recovered " + std::to_string(recovery_.journal.change_records) + " unsaved changes";
          if (recovery_.journal.last_change_unix_ns > 0)
            recovery_.message += " (painting up to " + clock_time(recovery_.journal.last_change_unix_ns) + ")";
          if (recovery_.journal.settings_records > 0)
            recovery_.message += " and the brush, registration and tracker settings";
          if (recovery_.journal.curve_records > 0) {
            recovery_.message += ", " + std::to_string(recovery_.journal.curve_records) + " curve changes";
            recover_curves();
          }
          if (!recovery_.journal.settings.empty()) {
            try {
              decode_settings(recovery_.journal.settings, jpath, project_);
            } catch (const IoError& e) {
              recovery_.message +=
                  "; the brush and tracker settings could not be restored (" + std::string(e.what()) + ")";
            }
          }
          if (!recovery_.journal.history_note.empty()) recovery_.message += "; " + recovery_.journal.history_note;
          if (!recovery_.journal.clean())
            recovery_.message += "; dropped " + std::to_string(recovery_.journal.dropped_bytes) +
                                 " bytes at the end of the journal: " + recovery_.journal.problem;
        } else {
          recovery_.journal = *scanned;
        }
      }
    }
    if (!unreadable.empty()) {
      recovery_.journal_found = true;
      recovery_.set_aside = set_aside(jpath);
      recovery_.message = "the journal beside the project could not be used (" + unreadable + "); it was moved to " +
                          recovery_.set_aside.string();
    } else if (recovery_.journal_found && !recovery_.replayed) {
      recovery_.set_aside = set_aside(jpath);
      recovery_.message = "discarded " + std::to_string(recovery_.journal.change_records) +
                          " unsaved changes; the journal was moved to " + recovery_.set_aside.string();
    }
  }

  const paint::Brush brush =
      project_.brushes.empty() ? default_brush(project_.mesh) : project_.brushes[project_.active_brush];
  canvas_ = std::make_unique<paint::Canvas>(project_.mesh, brush, options_.canvas);
  if (resume_at) {
    canvas_->replace_history(std::move(history));
    journal_ = JournalWriter::resume(jpath, *resume_at, project_.mesh, options_.journal);
    // The stroke in progress when the journal stopped is finished (the rebuilt history has it as a step).
    if (recovery_.journal.open_group) journal_->end_group(GroupKind::stroke);
  } else
    journal_ = std::make_unique<JournalWriter>(jpath, saved_, options_.journal);
  // The canvas may have given the mesh colours, normals or coefficients.
  journal_->sync_arrays(project_.mesh);
}

std::unique_ptr<Session> Session::create(const std::filesystem::path& mesh_path,
                                         const std::filesystem::path& project_path, const SessionOptions& options) {
  return create(new_project(mesh_path), project_path, options);
}

std::unique_ptr<Session> Session::create(Project project, const std::filesystem::path& project_path,
                                         const SessionOptions& options) {
  // What the canvas would add on opening, saved now so that a new project starts with an empty journal.
  project.mesh.ensure_colors();
  if (!project.mesh.has_normals()) compute_vertex_normals(project.mesh);
  save_project(project, project_path);
  std::error_code error;
  std::filesystem::remove(journal_path(project_path), error);
  return std::make_unique<Session>(project_path, options);
}

Session::~Session() = default;

void Session::journal_guarded(const std::function<void()>& write) {
  try {
    if (!journal_) journal_ = std::make_unique<JournalWriter>(journal_path(path_), saved_, options_.journal);
    if (resync_) {
      journal_->snapshot(project_.mesh);
      journal_->append_curves(CurveOp::replace, curves_.curves);  // a snapshot holds no curves
      resync_ = false;
      return;
    }
    write();
  } catch (const IoError&) {
    resync_ = true;
    throw;
  }
}

void Session::journal_changes(const paint::ChangeSet& changes) {
  if (changes.empty()) return;
  journal_guarded([&] { journal_->append(project_.mesh, changes); });
}

void Session::journal_group_end(GroupKind kind) {
  journal_guarded([&] { journal_->end_group(kind); });
}

const paint::ChangeSet& Session::paint(const paint::BrushPose& sensor_pose) {
  const paint::ChangeSet& changes = canvas_->paint(sensor_pose);
  journal_changes(changes);
  return changes;
}

void Session::end_stroke() {
  const bool was = canvas_->in_stroke();
  canvas_->end_stroke();
  if (was) journal_group_end(GroupKind::stroke);
}

const paint::ChangeSet& Session::undo() {
  end_stroke();
  const paint::ChangeSet& changes = canvas_->undo();
  journal_changes(changes);
  if (!changes.empty()) journal_group_end(GroupKind::undo);
  return changes;
}

const paint::ChangeSet& Session::redo() {
  end_stroke();
  const paint::ChangeSet& changes = canvas_->redo();
  journal_changes(changes);
  if (!changes.empty()) journal_group_end(GroupKind::redo);
  return changes;
}

void Session::set_brush(const paint::Brush& brush) {
  end_stroke();
  canvas_->set_brush(brush);
  if (project_.brushes.empty())
    project_.brushes.push_back(brush);
  else
    project_.brushes[project_.active_brush] = brush;
  journal_guarded([&] { journal_->sync_arrays(project_.mesh); });
  settings_changed();
}

void Session::settings_changed() {
  std::string settings;
  try {
    settings = encode_settings(project_);
  } catch (const InvalidInput& e) {
    throw IoError(journal_path(path_), std::string("settings not journaled: ") + e.what());
  }
  journal_guarded([&] { journal_->append_settings(settings); });
}

const paint::ChangeSet& Session::record_edit(paint::MeshDelta previous) {
  end_stroke();
  const paint::ChangeSet& changes = canvas_->record_edit(std::move(previous));
  journal_changes(changes);
  journal_group_end(GroupKind::edit);
  return changes;
}

void Session::save() {
  end_stroke();
  save_project(project_, path_);  // throws with the old file intact; the journal goes on
  saved_ = JournalBase::of(project_.id, project_.mesh);
  // The saved file now holds everything: a fresh journal starts from it. If creating it fails, the old
  // journal no longer matches the saved base (recovery would set it aside) and painting is unprotected
  // until the next write creates one.
  journal_.reset();
  resync_ = false;
  try {
    journal_ = std::make_unique<JournalWriter>(journal_path(path_), saved_, options_.journal);
  } catch (const IoError& e) {
    throw IoError(path_, std::string("saved, but the journal could not be restarted (painting is not protected "
                                     "until it can be): ") +
                             e.what());
  }
}

void Session::recover_curves() {
  // A journal cut between a topology change and the curves' replace record leaves curves off the mesh's
  // edges: those are dropped (the rest stay), and the curve history with them.
  try {
    validate_curves(curves_.curves, project_.mesh);
  } catch (const InvalidInput&) {
    std::vector<CurveChain> kept;
    for (CurveChain& chain : curves_.curves) {
      try {
        validate_curves(std::span<const CurveChain>(&chain, 1), project_.mesh);
        kept.push_back(std::move(chain));
      } catch (const InvalidInput&) {
      }
    }
    recovery_.message += " (" + std::to_string(curves_.curves.size() - kept.size()) +
                         " curves no longer fitting the mesh were dropped)";
    curves_.replace(std::move(kept));
  }
  project_.curves = curves_.curves;
}

void Session::journal_curves(CurveOp op, std::span<const CurveChain> chains, std::uint32_t removed) {
  project_.curves = curves_.curves;
  journal_guarded([&] { journal_->append_curves(op, chains, removed); });
}

void Session::curves_stroke(std::vector<CurveChain> added) {
  if (added.empty()) return;
  curves_.stroke(added);
  journal_curves(CurveOp::stroke, added);
}

bool Session::curves_undo() {
  if (curves_.undo.empty()) return false;
  const auto removed = static_cast<std::uint32_t>(curves_.undo.back().size());
  curves_.undo_stroke();
  journal_curves(CurveOp::undo, {}, removed);
  return true;
}

bool Session::curves_redo() {
  if (curves_.redo.empty()) return false;
  curves_.redo_stroke();
  journal_curves(CurveOp::redo, curves_.undo.back());
  return true;
}

void Session::curves_replace(std::vector<CurveChain> curves) {
  curves_.replace(std::move(curves));
  journal_curves(CurveOp::replace, curves_.curves);
}

void Session::sync_journal() {
  if (journal_) journal_->sync();
}

JournalStats Session::journal_stats() const { return journal_ ? journal_->stats() : JournalStats{}; }

}  // namespace scanpaint::session
