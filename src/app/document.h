#pragma once
// The painter's document: a project (NAME.scanpaint, session/) with its mesh, paint canvas and undo, the
// journal of every change, recovery after a crash, save and export; the registration wizard of its mesh and
// the registration, brush, tracker and view settings it keeps. No window, no GPU: what shows a change
// (the frame's uploads, the tools, a second canvas) listens as a DocumentObserver: a texel canvas for a
// textured mesh, say, would be made in document_opened, follow mesh_changed and go in document_closing.
//
// Errors never escape: a file that will not open, a brush the canvas refuses, a registration that cannot be
// solved become a message in the MessageLog and the call returns false.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "app/message_log.h"
#include "app/registration_wizard.h"
#include "core/mesh.h"
#include "core/progress.h"
#include "core/topology.h"
#include "curves/curve_tool.h"
#include "curves/patches.h"
#include "paint/brush.h"
#include "paint/canvas.h"
#include "session/session.h"
#include "spatial/surface_query.h"

namespace scanpaint::app {

class Document;

//! A journal of unsaved changes found on opening a project: the last session there ended without saving (a
//! crash, a kill, a power loss). The document stays as it was until recover() decides.
struct RecoveryOffer {
  std::filesystem::path project;
  session::JournalReplay journal;  //!< what the journal holds (scanned, not applied)
  //! For the dialog: "12 strokes (3400 changes) painted until 2024-05-01 14:03:12 were not saved".
  std::string summary;
};

//! What follows the document. Every call is made after the document's own state is updated. The document
//! never calls an observer from its destructor; an observer must outlive it or remove itself.
class DocumentObserver {
 public:
  virtual ~DocumentObserver() = default;
  //! A project was opened: a new mesh, session and wizard (the previous ones are gone).
  virtual void document_opened(Document&) {}
  //! The open project is about to close (discard_changes or another one opening): its mesh goes.
  virtual void document_closing(Document&) {}
  //! The mesh changed (paint, undo, redo, displacement): the canvas's change set, or nullptr when what
  //! changed is not known (a change applied but not journaled), meaning all of it.
  virtual void mesh_changed(Document&, const paint::ChangeSet*) {}
  //! Strokes are closed (ended, undone, redone, saved): the next sample starts a new one.
  virtual void strokes_closed(Document&) {}
};

class Document {
 public:
  explicit Document(MessageLog& messages);
  ~Document();
  Document(const Document&) = delete;
  Document& operator=(const Document&) = delete;

  void add_observer(DocumentObserver* observer);
  void remove_observer(DocumentObserver* observer);

  // Opening. Each change of document calls document_opened on the observers.
  //! A .scanpaint file opens as a project (offering recovery first when its journal holds unsaved changes:
  //! see recovery_offer). A mesh file opens as the project project_path_for(mesh) names: created there
  //! from the mesh, or, when one is there already, that project is opened instead (and a message says so).
  //! On failure keeps the current document and reports the error. `progress` (may be null) hears about
  //! the index builds.
  bool open(const std::filesystem::path& path, const Progress* progress = nullptr);
  //! Makes a fresh project at `project` from the mesh file (replacing any project and journal there, making
  //! the directory if needed) and opens it.
  bool create_project(const std::filesystem::path& mesh_path, const std::filesystem::path& project,
                      const Progress* progress = nullptr);
  //! Takes a mesh made in memory, `name` standing for its file: a new project is made at
  //! project_path_for(name), or at a numbered name beside it when that is taken.
  bool set_mesh(Mesh mesh, const std::filesystem::path& name, const Progress* progress = nullptr);
  //! Opens the first file dropped on the window.
  bool drop_files(std::span<const std::filesystem::path> paths, const Progress* progress = nullptr);
  //! Ctrl+S: saves the project atomically and starts a fresh journal. On failure (no permission, disk full)
  //! the previous project file is intact, the journal still holds every change, and a message says so.
  bool save();
  //! Ends the stroke, then writes the painted mesh as PLY or GLB (or 3MF, VRML, STL for printing), by
  //! extension, atomically; anything else is refused.
  bool export_mesh(const std::filesystem::path& path);
  //! <project stem>.ply beside the project.
  std::filesystem::path default_export_path() const;
  //! Closes the document without saving and sets its journal aside (renamed beside the project, never
  //! deleted), so that the next opening does not offer its changes.
  bool discard_changes();

  // Recovery.
  //! Set while a journal's unsaved changes wait for a decision.
  const std::optional<RecoveryOffer>& recovery_offer() const { return offer_; }
  //! Opens the offered project: replay applies the journal (exactly the paint that was on screen, then the
  //! brushes, registration and tracker settings it recorded); discard sets the journal aside.
  bool recover(session::Recovery choice, const Progress* progress = nullptr);

  //! Where a mesh file's project lives: <dir>/<stem>.scanpaint beside the mesh when that directory is
  //! writable, else <state_dir()>/<stem>-<hash of the mesh's absolute path>.scanpaint.
  static std::filesystem::path project_path_for(const std::filesystem::path& mesh_path);
  //! $XDG_STATE_HOME/scanpaint/projects, else ~/.local/state/scanpaint/projects.
  static std::filesystem::path state_dir();

  bool has_mesh() const { return session_ != nullptr; }
  const Mesh& mesh() const { return *mesh_; }
  //! The project file.
  const std::filesystem::path& path() const { return path_; }
  //! Changes (paint or settings) since the last save; they are in the journal.
  bool modified() const { return modified_; }
  const session::Session* session() const { return session_.get(); }
  //! Counts the documents opened, so that panels notice a new one.
  std::uint64_t generation() const { return generation_; }
  //! Ray queries on the mesh (picking), kept up to date with its changes; null with no document.
  const spatial::SurfaceQuery* picker() const { return picker_.get(); }
  //! Mean edge length of the mesh, in its units (0 with no document).
  float mean_edge() const { return mean_edge_; }

  //! Journal and canvas settings for the sessions this document opens (tests turn fdatasync off).
  session::SessionOptions session_options;
  //! Weld a mesh's vertices at equal positions when it is opened as a new project (the open dialog's
  //! checkbox, `paint --weld`); an existing project opens as saved.
  bool weld_on_open = false;

  // Painting, through the session (journaled). Each change reaches the observers' mesh_changed.
  //! One sample of the current stroke at a pose in mesh coordinates (mouse or tracker). Returns false and
  //! reports when the pose is unusable or no document is open.
  bool paint(const paint::BrushPose& pose);
  //! Closes the strokes (strokes_closed) and journals the end of the current one.
  void end_stroke();
  bool undo();
  bool redo();
  bool can_undo() const { return session_ && session_->canvas().can_undo(); }
  bool can_redo() const { return session_ && session_->canvas().can_redo(); }
  std::size_t undo_depth() const { return session_ ? session_->canvas().history().undo_depth() : 0; }
  //! Painted samples since the document was opened, and since the last take_samples_painted().
  std::uint64_t total_samples_painted() const { return total_samples_; }
  std::size_t take_samples_painted() { return std::exchange(samples_since_take_, 0); }

  // Curves: the curve tool (curves/curve_tool.h) traces patch boundaries over the mesh, snapping them into a
  // network whose closed loops cut patches (curves/patches.h). Its strokes, undo and redo are journaled and
  // saved with the project (session::Session::curves_stroke...), so recovery brings them back with their
  // undo history. A topology change of the mesh (displacement splitting edges, or the undo of splits)
  // rethreads the curves along the new edges (curves::rethread_chains) and journals the network whole; the
  // curve undo history starts afresh there.
  //! While on, paint() and end_stroke() trace curves instead of painting: the mouse's curve tool and the
  //! tracked stylus alike. Turning it on or off ends the stroke in progress.
  void set_curve_mode(bool on);
  bool curve_mode() const { return curve_mode_; }
  //! The network (null until the curve tool is first used in this document and there are no saved curves).
  const curves::CurveNetwork* curve_network() const;
  //! The tip points of the curve stroke in progress (null when none).
  const std::vector<Vec3f>* curve_in_progress() const;
  //! Per-face patch labels of the network's loops (null without curves).
  const curves::PatchLabels* patches() const { return patches_ ? &*patches_ : nullptr; }
  //! Counts the changes of the network, its patches and the surface under them (for the view).
  std::uint64_t curves_revision() const { return curves_revision_; }
  //! Undo and redo of curve strokes (Ctrl+Z, Ctrl+Shift+Z with the curve tool); false when there is none.
  bool curve_undo();
  bool curve_redo();
  bool can_curve_undo() const { return curve_tool_ && curve_tool_->can_undo(); }
  bool can_curve_redo() const { return curve_tool_ && curve_tool_->can_redo(); }
  //! Writes the network as CURVES.json (curves/network_file.h) atomically, for `scanpaint trace --network`;
  //! false, with a message, when there are no curves or the write fails.
  bool export_curves(const std::filesystem::path& path);
  //! The curve tool's settings; trace.max_distance 0 and a negative snap_radius take 2% of the mesh's
  //! bounding-box diagonal (as `scanpaint trace`). Used when the tool is next made (a document opening).
  curves::CurveToolOptions curve_options = [] {
    curves::CurveToolOptions o;
    o.snap_radius = -1;
    return o;
  }();

  // The brush: the canvas's while a document is open, else the one new projects start with (sized for
  // their mesh).
  const paint::Brush& brush() const;
  //! Gives the canvas the brush (journaled with the project's settings). Throws InvalidInput when the
  //! canvas refuses it (nothing changes) and IoError when only the journal record failed (the canvas has it).
  void set_brush(const paint::Brush& brush);

  // Settings kept in the project (journaled as they change).
  const session::TrackerSettings* project_tracker() const;
  //! Journals the tracker panel's settings into the project; false (with a message) when refused.
  bool set_project_tracker(const session::TrackerSettings& settings);
  //! The project's View > Up axis ("+y" etc., render::up_axis_name); journaled when it changes.
  void set_view_up_axis(const std::string& name);

  // Registration. The wizard works on this document's mesh; every alignment it makes becomes the project's
  // registration (journaled). Actions that may fail are reported.
  RegistrationWizard* wizard() { return wizard_.get(); }
  const RegistrationWizard* wizard() const { return wizard_.get(); }
  //! The units the tracker's samples are in (the source's), and the mesh's as the user declares them.
  LengthUnit tracker_units = LengthUnit::in;
  LengthUnit mesh_units = LengthUnit::unknown;
  bool wizard_rough();
  bool wizard_horn();
  bool wizard_icp();
  //! Auto alignment; the scale from the units of tracker and mesh, else from `mesh_units_per_tracker_unit`.
  bool wizard_auto(std::optional<double> mesh_units_per_tracker_unit = std::nullopt);
  //! Applies the ambiguous automatic alignment that Auto refused (the wizard's pending one: the best guess,
  //! then ICP), marked ambiguous with its confidence; journaled as wizard_auto. False, with an error message,
  //! when there is none or the samples changed since.
  bool wizard_accept_ambiguous();
  bool wizard_save(const std::filesystem::path& path);
  bool wizard_load(const std::filesystem::path& path);
  //! A known registration (identity: tracker frame = mesh frame), journaled; the wizard is then done.
  bool set_registration(const Similarity& mesh_from_tracker);
  //! Journals the wizard's current alignment (after a hand refinement, say) as the project's registration.
  void registration_changed();

 private:
  bool open_project(const std::filesystem::path& project, const Progress* progress);
  bool open_session(const std::filesystem::path& project, session::Recovery recovery, const Progress* progress);
  bool create_session(session::Project project, const std::filesystem::path& path, const Progress* progress);
  bool adopt(std::unique_ptr<session::Session> session, const Progress* progress);
  void close();
  void settings_changed();
  void close_strokes();
  //! Runs a session call that changes the mesh, then tells the observers. A journal failure leaves the
  //! change applied (and on screen) and is reported.
  template <typename F>
  bool mesh_change(const char* what, F&& call);
  template <typename F>
  bool guarded(const char* what, F&& action);
  void reset_curves();
  curves::CurveToolOptions effective_curve_options() const;
  bool ensure_curve_tool();
  void update_patches();
  bool trace(const paint::BrushPose& pose);
  void end_trace();
  void curves_after_topology_change();

  MessageLog& messages_;
  std::vector<DocumentObserver*> observers_;
  std::unique_ptr<session::Session> session_;
  const Mesh* mesh_ = nullptr;  // the session's
  std::unique_ptr<spatial::SurfaceQuery> picker_;
  std::unique_ptr<RegistrationWizard> wizard_;
  std::filesystem::path path_;
  bool modified_ = false;
  std::uint64_t generation_ = 0;
  std::optional<RecoveryOffer> offer_;
  float mean_edge_ = 0;
  //! The brush with no document open: the last document's, or the default.
  paint::Brush loose_brush_;
  // The curve tool and what it refers to besides the mesh and the picker (made on first use).
  bool curve_mode_ = false;
  std::unique_ptr<Topology> curve_topology_;
  std::unique_ptr<curves::CurveTool> curve_tool_;
  std::optional<curves::PatchLabels> patches_;
  std::uint64_t curves_revision_ = 0;
  std::size_t samples_since_take_ = 0;
  std::uint64_t total_samples_ = 0;
};

}  // namespace scanpaint::app
