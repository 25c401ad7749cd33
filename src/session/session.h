#pragma once
// A painting session on a project file: the canvas, the journal that protects every change as it is made,
// atomic saves, and recovery after a crash.
//
//   PROJECT.scanpaint           the saved state (project.h)
//   PROJECT.scanpaint.journal   every change since that save (journal.h)
//
// Opening a project whose journal holds changes (paint, or settings alone) means the last session ended
// without saving (a crash, a power loss, a kill). Recovery::replay applies the journal's good records to the
// saved mesh, which gives exactly the attributes that were on screen (bit for bit) up to the last record
// written, and painting goes on in the same journal, with the brushes and settings the journal last
// recorded; Recovery::discard sets the journal aside (renamed, never deleted). Recovery also rebuilds the
// undo and redo stacks from the journal's groups (journal.h, "Undo after recovery"), back to the last save,
// and the stroke that was in progress is finished as one undo step.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "paint/canvas.h"
#include "session/journal.h"
#include "session/project.h"

namespace scanpaint::session {

enum class Recovery { replay, discard };

struct SessionOptions {
  Recovery recovery = Recovery::replay;
  JournalOptions journal;
  paint::CanvasOptions canvas;
};

struct RecoveryReport {
  bool journal_found = false;       //!< a journal with changes, or an unreadable one, was beside the project
  bool replayed = false;            //!< its changes were applied
  JournalReplay journal;            //!< what it held (when it could be read)
  std::filesystem::path set_aside;  //!< where it was moved when not replayed
  std::string message;              //!< for the user
};

//! PROJECT + ".journal".
std::filesystem::path journal_path(const std::filesystem::path& project_path);

//! What the journal beside a project holds, without applying it (so the app can offer recovery); nullopt
//! when there is no journal. Throws IoError when the file is there but is not a journal.
std::optional<JournalReplay> inspect_journal(const std::filesystem::path& project_path);

class Session {
 public:
  //! Loads the project, recovers (or sets aside) its journal as options.recovery says, builds the canvas
  //! with the project's active brush (a sphere of 1/50 of the mesh diagonal when it has none) and starts
  //! journaling. Throws IoError / ResourceLimit as load_project, IoError when the journal cannot be written.
  explicit Session(const std::filesystem::path& project_path, const SessionOptions& options = {});
  //! Makes a project from a mesh file (new_project), saves it at project_path and opens it.
  static std::unique_ptr<Session> create(const std::filesystem::path& mesh_path,
                                         const std::filesystem::path& project_path, const SessionOptions& options = {});
  //! Saves `project` (new_project) at project_path, replacing any project and journal there, and opens it.
  //! Throws as save_project and the constructor.
  static std::unique_ptr<Session> create(Project project, const std::filesystem::path& project_path,
                                         const SessionOptions& options = {});
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  const RecoveryReport& recovery() const { return recovery_; }
  const Project& project() const { return project_; }
  //! Registration, brushes and tracker settings may be edited here; the mesh only through the canvas.
  Project& project() { return project_; }
  const Mesh& mesh() const { return project_.mesh; }
  const paint::Canvas& canvas() const { return *canvas_; }
  const std::filesystem::path& path() const { return path_; }

  //! Canvas::paint, then journals what changed. If the journal write fails the change stays applied and
  //! IoError says so; the next successful write (a full snapshot) brings the journal up to date again.
  const paint::ChangeSet& paint(const paint::BrushPose& sensor_pose);
  void end_stroke();
  const paint::ChangeSet& undo();
  const paint::ChangeSet& redo();
  //! Canvas::set_brush, and the brush becomes the project's active one. Throws as Canvas::set_brush.
  void set_brush(const paint::Brush& brush);
  const paint::ChangeSet& record_edit(paint::MeshDelta previous);
  //! Journals the project's settings after the caller changed them through project() (registration,
  //! tracker, brushes), so that recovery restores them too. Throws IoError as paint().
  void settings_changed();

  //! Saves the project atomically, then starts a fresh journal from the saved state. On IoError (disk
  //! full, no permission, the directory gone) the previous project file is intact and the journal goes on,
  //! so nothing painted is lost.
  void save();
  // The curve network (the painter's curve tool), journaled as it changes and saved in the project (CURV).
  // The caller (app/document.h) traces and snaps with curves::CurveTool and tells the session what the
  // stroke, undo or redo did; the session keeps the same network and undo steps (CurveHistory), journals each
  // change, and after a crash recovers both. Each call updates project().curves. Throws IoError when the
  // journal write fails (the change is kept, as for paint; the next write resynchronises).
  const CurveHistory& curves() const { return curves_; }
  //! A stroke added these curves (as the network stores them, after snapping); nothing for none.
  void curves_stroke(std::vector<CurveChain> added);
  //! Undoes or redoes the last curve stroke; false (nothing journaled) when there is none.
  bool curves_undo();
  bool curves_redo();
  //! The whole network replaced (a topology change rethreaded it); the curve undo history starts afresh.
  void curves_replace(std::vector<CurveChain> curves);

  //! fdatasync the journal now. Throws IoError.
  void sync_journal();
  JournalStats journal_stats() const;

 private:
  void journal_changes(const paint::ChangeSet& changes);
  void journal_group_end(GroupKind kind);
  void journal_guarded(const std::function<void()>& write);

  std::filesystem::path path_;
  SessionOptions options_;
  Project project_;
  RecoveryReport recovery_;
  std::unique_ptr<paint::Canvas> canvas_;
  std::unique_ptr<JournalWriter> journal_;
  JournalBase saved_;
  CurveHistory curves_;
  void recover_curves();
  void journal_curves(CurveOp op, std::span<const CurveChain> chains, std::uint32_t removed = 0);
  //! A journal write failed: the next one must be a full snapshot.
  bool resync_ = false;
};

}  // namespace scanpaint::session
