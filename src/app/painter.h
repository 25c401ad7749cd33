#pragma once
// The painter's application logic, with no window: it puts together the document (document.h: the project,
// its journal, recovery, save and export, the registration wizard), the brush (brush_controller.h), the mouse
// tools (tool_controller.h), the tracked stylus (stylus_input.h), the view, the messages and the commands
// for the window (command_queue.h), and draws each frame: it uploads what changed and builds the overlay.
// The GLFW window (window.h) and the tests drive it through the same calls; it talks to the GPU only through
// render::Renderer, so the tests run it on a NullRenderer.
//
// Errors never escape: a file that will not open, a brush that is out of range, a registration that cannot
// be solved become a message in messages() and the call returns false.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "app/brush_controller.h"
#include "app/command_queue.h"
#include "app/document.h"
#include "app/message_log.h"
#include "app/stylus_input.h"
#include "app/tool_controller.h"
#include "app/view.h"
#include "render/camera.h"
#include "render/mesh_sync.h"
#include "render/renderer.h"
#include "tracking/pose.h"

namespace scanpaint::app {

struct FrameStats {
  double frame_ms = 0;              //!< as measured by the caller (window loop)
  render::FrameUpload upload;       //!< this frame's mesh upload
  std::size_t samples_painted = 0;  //!< paint samples applied since the previous frame
  std::uint64_t overlay_bytes = 0;
};

//! One drawn frame, as the input script's `stats` command writes it.
struct FrameRecord {
  //! From the start of this draw_frame() to the start of the next one (the frame's whole period: its
  //! drawing, the panels, the buffer swap, the events), or to the `stats` call for the newest frame.
  double ms = 0;
  //! The upload and draw calls inside draw_frame() (a GL driver may finish the drawing later, in the swap).
  double draw_ms = 0;
  render::FrameKind kind = render::FrameKind::full;
  std::uint64_t triangles = 0;  //!< mesh triangles drawn
};

class Painter final : private DocumentObserver {
 public:
  explicit Painter(render::Renderer& renderer);
  ~Painter() override;
  Painter(const Painter&) = delete;
  Painter& operator=(const Painter&) = delete;

  // The pieces.
  Document& document() { return document_; }
  const Document& document() const { return document_; }
  BrushController& brushes() { return brushes_; }
  const BrushController& brushes() const { return brushes_; }
  ToolController& tools() { return tools_; }
  const ToolController& tools() const { return tools_; }
  StylusInput& stylus() { return stylus_; }
  const StylusInput& stylus() const { return stylus_; }
  View& view() { return view_; }
  const View& view() const { return view_; }
  //! What the window must do between frames (open a file, show its dialog, recover, quit).
  CommandQueue& commands() { return commands_; }
  const CommandQueue& commands() const { return commands_; }
  MessageLog& messages() { return messages_; }
  const MessageLog& messages() const { return messages_; }
  render::Renderer& renderer() { return renderer_; }

  //! The sample a tracker would deliver with the stylus at tools().mouse_pose(x, y) (StylusInput::sample_at):
  //! the input script's stand-in for a live stylus, fed to stylus().tracker_samples like one.
  std::optional<tracking::PoseSample> tracker_sample_at(float x_px, float y_px, bool pressed) const;

  // The view.
  //! The mesh axis drawn up (View > Up axis), kept in the project (journaled like any setting) and restored
  //! when it opens; a project from before the setting existed opens with +Y.
  render::UpAxis up_axis() const { return view_.camera.up; }
  void set_up_axis(render::UpAxis axis);
  //! Mean edge length of the mesh in pixels at the target's depth (paper §3: about a pixel or less).
  float mean_edge_pixels() const;

  //! Uploads what changed since the last frame (everything after a load), builds the overlay and draws.
  //! frame_ms is the caller's measure of the previous frame, for the stats.
  const FrameStats& draw_frame(double frame_ms = 0);
  const FrameStats& last_frame() const { return frame_stats_; }
  //! The frames drawn since the last write_frame_stats() (at most kMaxFrameRecords, the newest kept).
  const std::vector<FrameRecord>& frame_records() const { return frame_records_; }
  static constexpr std::size_t kMaxFrameRecords = 1u << 16;
  //! Writes frame_records() as JSON to `path`, atomically, and forgets them (the script's `stats PATH`):
  //!   {"frames": [{"ms": 16.4, "draw_ms": 0.8, "kind": "lazy", "triangles": 1200}, ...],
  //!    "count": N, "full": F, "lazy": L, "dropped": D}
  //! dropped counts older frames forgotten past kMaxFrameRecords. False, with a message, if it cannot write.
  bool write_frame_stats(const std::filesystem::path& path);
  //! Faces tinted by their patch in the overlay at most (beyond: the patches are not tinted, the curves
  //! still drawn), so that a huge mesh does not send tens of megabytes of overlay every frame.
  static constexpr std::size_t kMaxPatchTintFaces = 200000;
  //! The frame description draw_frame() uses.
  render::FrameDesc frame_desc() const;

 private:
  void document_opened(Document&) override;
  void mesh_changed(Document&, const paint::ChangeSet* changes) override;
  void build_overlay();
  void add_curves_to_overlay();
  void build_patch_tint();

  render::Renderer& renderer_;
  // Declared before the pieces that refer to them.
  MessageLog messages_;
  CommandQueue commands_;
  View view_;
  Document document_{messages_};
  BrushController brushes_{document_, messages_};
  ToolController tools_{document_, brushes_, view_, commands_, messages_};
  StylusInput stylus_{document_, messages_};

  render::MeshSync sync_;
  render::Overlay overlay_;
  //! The patches' tint (one blended triangle per face, in face order), rebuilt when the curves change.
  std::vector<render::OverlayVertex> patch_tint_;
  std::uint64_t patch_tint_revision_ = ~std::uint64_t{0};
  std::uint64_t patch_tint_generation_ = ~std::uint64_t{0};
  FrameStats frame_stats_;
  std::vector<FrameRecord> frame_records_;
  std::size_t frame_records_dropped_ = 0;
  std::chrono::steady_clock::time_point last_frame_start_{};
};

}  // namespace scanpaint::app
