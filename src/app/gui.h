#pragma once
// The Dear ImGui panels: menu, brush, tracker, registration wizard, stats overlay, messages and a file
// dialog. Each control calls an action of one of the painter's pieces (document, brushes, tools, stylus) or
// of the TrackerSession, or queues a command for the window (Painter::commands: open a file, recover,
// quit); nothing here decides anything the tests would need to see. Needs a current ImGui context between
// NewFrame() and Render().

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/brush_presets.h"
#include "app/painter.h"
#include "app/tracker_session.h"
#include "app/volume_dialog.h"

namespace scanpaint::app {

//! What the Registration panel says about an automatic alignment Auto refused as ambiguous: a headline, the
//! message naming the ambiguity, how to settle it with pairs, and the Accept button's label with the
//! confidence. nullopt when nothing is pending.
struct AmbiguityNotice {
  std::string headline;
  std::string message;
  std::string guidance;
  std::string accept_label;
};
std::optional<AmbiguityNotice> ambiguity_notice(const RegistrationWizard& wizard);

class Gui {
 public:
  //! Draws every panel for this frame.
  void draw(Painter& painter, TrackerSession& tracker);
  //! Opens the file dialog to pick a mesh (Ctrl+O).
  void open_mesh_dialog(const Painter& painter);
  //! For a path to open (chosen, dropped or given on the command line): a CT or MRI volume (a volume file, a
  //! DICOM folder or one of its .dcm slices) starts the volume dialog, which makes the mesh, and returns
  //! true (also when the volume cannot be read: the error goes to the painter's messages); anything else is
  //! left to Document::open (false).
  bool open_if_volume(Painter& painter, const std::filesystem::path& path);
  TrackerSettings tracker_settings;

 private:
  enum class DialogPurpose {
    open_mesh,
    export_mesh,
    open_registration,
    save_registration,
    replay,
    record,
    brush_load,
    brush_save,
    volume_load,
    image_load
  };
  void draw_menu(Painter& painter);
  void draw_brush_panel(Painter& painter);
  //! The colour source choice and its parameters; returns whether the user changed any.
  bool draw_source_controls(Painter& painter, BrushSettings& settings, float diagonal);
  //! The pressure response (on/off, size and alpha ranges, curve) and its curves drawn; returns whether changed.
  bool draw_pressure_controls(BrushSettings& settings);
  void draw_tracker_panel(Painter& painter, TrackerSession& tracker);
  //! The stations' radio buttons: stylus 1-4, reference none or 1-4 (the other role's station disabled).
  void draw_station_choice(Painter& painter, const TrackerSession& tracker);
  //! Applies a station choice to the painter (which keeps it in the project) and, when it takes it, to the panel.
  void choose_tracker_stations(Painter& painter, int stylus, std::optional<int> reference);
  void draw_registration_panel(Painter& painter, TrackerSession& tracker);
  void draw_stats(const Painter& painter, const TrackerSession& tracker);
  void draw_messages(Painter& painter);
  void draw_recovery(Painter& painter);
  void sync_tracker_settings(const Painter& painter);
  void draw_file_dialog(Painter& painter);
  void open_dialog(DialogPurpose purpose, const std::filesystem::path& start, const std::string& name = {});

  //! Opened when File > Open picks a volume instead of a mesh.
  VolumeDialog volume_dialog_;
  bool dialog_open_ = false;
  bool dialog_popup_pending_ = false;
  DialogPurpose dialog_purpose_ = DialogPurpose::open_mesh;
  std::filesystem::path dialog_dir_;
  std::string dialog_name_;
  std::string registration_path_ = "REG.json";
  std::string record_path_ = "POSES.csv";
  float object_size_in_ = 0;
  std::vector<BrushPreset> presets_;
  float presets_diagonal_ = 0;
  std::uint64_t tracker_settings_generation_ = 0;
};

}  // namespace scanpaint::app
