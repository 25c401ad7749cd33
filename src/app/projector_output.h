#pragma once
// The painter's projector (issue 16): what a calibrated projector aimed at the object must show, so that the
// paint appears on the physical object. No window and no GL here: it keeps the calibration (PROJECTOR.json),
// a copy of the document's mesh in the projector's colours (projector/projector_colors.h: paint only or the
// whole model, compensated for the object's own colour or not) with the vertices that changed since the last
// frame, and the object's placement in the tracker frame for the moment a frame is shown: through the
// registration and, with an object sensor (the reference station), that sensor's newest pose predicted to
// the display time (tracking/pose_prediction.h: the sample's age plus the frame time). render::
// GlProjectorRenderer draws it; the window (projector_window.h) and the headless demo show it.
//
// The placement: registration maps anchored tracker points to the mesh (tracking/object_reference.h:
// anchored = A ∘ R_now⁻¹ ∘ p, A the reference sensor's pose at the anchor, R_now its pose now), so a mesh
// point m is now at R_now ∘ A⁻¹ ∘ registration⁻¹ (m) in the tracker frame, where the projector's calibration
// lives.

#include <chrono>
#include <filesystem>
#include <optional>
#include <span>

#include "app/document.h"
#include "app/message_log.h"
#include "app/stylus_input.h"
#include "core/mesh.h"
#include "core/transform.h"
#include "projector/projector_colors.h"
#include "projector/projector_file.h"
#include "render/mesh_sync.h"
#include "render/renderer.h"
#include "tracking/pose_prediction.h"

namespace scanpaint::app {

struct ProjectorPlacement {
  //! Tracker points (the projector's calibration frame, now) to mesh coordinates.
  Similarity mesh_from_tracker;
  //! How far the object sensor's newest sample was extrapolated (0 without prediction or without a sensor).
  double horizon_ms = 0;
};

class ProjectorOutput final : private DocumentObserver {
 public:
  //! All three must outlive it.
  ProjectorOutput(Document& document, const StylusInput& stylus, MessageLog& messages);
  ~ProjectorOutput() override;
  ProjectorOutput(const ProjectorOutput&) = delete;
  ProjectorOutput& operator=(const ProjectorOutput&) = delete;

  //! Reads PROJECTOR.json; false, with an error message naming the file and key, when it cannot.
  bool load(const std::filesystem::path& path);
  void set_record(projector::ProjectorRecord record);
  const std::optional<projector::ProjectorRecord>& record() const { return record_; }
  //! Counts set_record calls, so that a window notices a new calibration.
  std::uint64_t generation() const { return generation_; }

  const projector::ProjectorColorOptions& color_options() const { return options_; }
  //! Recolours every vertex (the next flush sends all colours).
  void set_color_options(const projector::ProjectorColorOptions& options);
  //! Predict the object sensor's pose to the display time (on by default).
  bool predict = true;
  //! The tracker's own latency before a sample reaches the host (the device's estimate), seconds: added to
  //! the horizon, which otherwise counts from the sample's arrival. The window sets it from TrackerSession.
  double device_latency_s = 0;

  //! The mesh in the projector's colours (positions and triangles as the document's), nullptr with no
  //! document open.
  const Mesh* mesh() const { return has_mesh_ ? &mesh_ : nullptr; }
  //! The object's own colours the compensation divides by (the scan's, or white); one per original vertex.
  std::span<const Rgba8> own_colors() const { return own_; }
  //! Sends the renderer what changed since the last flush (everything after a load or a new renderer:
  //! mark_all()).
  render::FrameUpload flush(render::Renderer& renderer);
  void mark_all() { sync_.mark_all(); }

  //! Where the mesh is for a frame shown at `display`: nullopt with no document, no registration, or an
  //! object sensor configured that has not reported (the projector then shows black).
  std::optional<ProjectorPlacement> placement(std::chrono::steady_clock::time_point display);

 private:
  void document_opened(Document&) override;
  void document_closing(Document&) override;
  void mesh_changed(Document&, const paint::ChangeSet* changes) override;
  void rebuild();
  void recolor_all();
  void find_own_colors();

  Document& document_;
  const StylusInput& stylus_;
  MessageLog& messages_;
  std::optional<projector::ProjectorRecord> record_;
  std::uint64_t generation_ = 0;
  projector::ProjectorColorOptions options_;
  bool has_mesh_ = false;
  Mesh mesh_;
  std::vector<Rgba8> own_;
  bool own_ready_ = false;
  render::MeshSync sync_;
  //! The cursor's configuration (the velocity low-passed at 20 Hz, at most 0.1 s ahead); the horizon is
  //! given per frame.
  tracking::PosePrediction prediction_{tracking::PredictionConfig{0.0, 20.0, 0.1, 0.25}};
};

}  // namespace scanpaint::app
