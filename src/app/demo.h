#pragma once
// `scanpaint demo`: the painter on the glmark2 bunny driven by the virtual Fastrak, whose object carries a
// second sensor (station 2, the painter's reference station). It collects samples by running the virtual
// stylus over the object, registers automatically (no pairs), paints a stroke with each brush (sphere,
// cylinder, airbrush cone, blend, distance, gloss, a checkerboard solid texture, a short displacement pull),
// turning and shifting the object half way through (the one registration stays valid through the object's
// sensor), then one stroke with the mouse, and then leaves the stylus and the mouse to the user. The same
// DemoSession runs in the window (one step per frame) and headless (run_headless_demo), where it writes the
// painted mesh and renders.

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/painter.h"
#include "app/tracker_session.h"
#include "render/headless_context.h"
#include "render/renderer.h"

namespace scanpaint::app {

struct DemoOptions {
  std::filesystem::path mesh = "/usr/share/glmark2/models/bunny.obj";
  std::filesystem::path output_dir = "scanpaint-demo";
  //! Fewer samples, faster strokes and a quicker move of the object (about three times quicker), for tests.
  bool quick = false;
  std::uint64_t seed = 1;
  int width = 1024;
  int height = 768;
};

//! Where one tracker stroke of the demo truly went, from the virtual world: the stylus tip at each moment
//! its button was held (every 1/480 s of the script), mapped into mesh coordinates through the object's
//! placement at that moment. Surface strokes touch the mesh there; the airbrush hovers above it.
struct DemoStrokeTruth {
  std::string name;
  bool after_move = false;  //!< painted after the object's move
  float radius = 0;         //!< the brush's radius (mesh units)
  //! For a sphere brush painting over: the colours it lays down exactly (one, or a checkerboard's two),
  //! so that the vertices it painted can be told apart; empty for the other brushes.
  std::vector<Rgba8> colors;
  std::vector<Eigen::Vector3d> tips;
  //! Median distance between a tip and where the same tracker position lies on the object as it was
  //! placed before the move (mesh units): how far off painting without the object's sensor would be.
  double unreferenced_offset = 0;
};

struct DemoReport {
  std::size_t registration_samples = 0;
  std::optional<registration::RegistrationRecord> registration;
  //! Largest distance, over the mesh's bounding-box corners, between where the estimated and the hidden
  //! true registration put them (mesh units), and the same relative to the mesh diagonal.
  double registration_error = 0;
  double registration_error_relative = 0;
  std::vector<std::string> strokes;  //!< brush names, in the order painted
  //! The object's move between two tracker strokes: the turn (degrees) and the shift of its centre (inches)
  //! the virtual world made, and the first stroke painted after it.
  double object_turn_deg = 0;
  double object_shift_in = 0;
  std::string first_stroke_after_move;
  std::vector<DemoStrokeTruth> stroke_truth;  //!< one per planned tracker stroke, in order
  std::size_t samples_painted = 0;
  std::size_t vertices_painted = 0;  //!< vertices whose colour or coefficients differ from the start
  std::size_t vertices_added = 0;    //!< by the displacement's edge splits (appended after the originals)
  std::size_t vertices_moved = 0;    //!< original vertices the displacement moved
  //! The checkerboard stroke's two colours.
  std::array<Rgba8, 2> texture_colors{};
  std::uint64_t partial_upload_bytes = 0;  //!< bytes of the frames that uploaded changed ranges only
  std::size_t frames = 0;
  std::vector<std::filesystem::path> files;
};

class DemoSession {
 public:
  enum class Phase { start, scanning, registering, painting, mouse, finished, failed };

  //! The painter must have the mesh open.
  DemoSession(Painter& painter, TrackerSession& tracker, DemoOptions options);

  //! One frame: feeds the tracker's new samples to the painter (switching brushes between strokes) and
  //! moves the session on. Returns false once finished or failed; the tracker keeps feeding after that
  //! while step() is still called, so the stylus stays usable.
  bool step();
  Phase phase() const { return phase_; }
  const std::string& status() const { return status_; }
  const std::string& failure() const { return failure_; }
  DemoReport& report() { return report_; }

 private:
  struct Stroke {
    std::string name;
    paint::Brush brush;
    std::vector<Eigen::Vector3d> points;
    //! A sphere painting over: the colours it lays down exactly (DemoStrokeTruth::colors).
    std::vector<Rgba8> exact_colors;
  };
  void start_scan();
  void register_samples();
  void start_strokes();
  std::vector<Stroke> plan_strokes() const;
  void feed(std::span<const tracking::PoseSample> samples);
  void record_truth();
  void mouse_stroke_step();
  void fail(const std::string& why);

  Painter& painter_;
  TrackerSession& tracker_;
  DemoOptions options_;
  Phase phase_ = Phase::start;
  std::string status_ = "starting";
  std::string failure_;
  DemoReport report_;
  std::vector<Rgba8> start_colors_;
  std::vector<Material> start_materials_;
  std::vector<Vec3f> start_positions_;
  std::vector<Stroke> strokes_;
  std::vector<double> stroke_starts_s_;  // script times (tracking::stroke_start_times_s)
  std::size_t move_before_ = 0;          // the object moves before this stroke
  int stroke_index_ = -1;
  bool was_pressed_ = false;
  //! Whether every sample of the virtual Fastrak's script has been fed: one received after the moment the
  //! script was first seen finished has (records arrive in order).
  bool fed_whole_script();
  std::optional<std::chrono::steady_clock::time_point> script_end_seen_;
  std::chrono::steady_clock::time_point last_fed_received_{};
  int mouse_step_ = 0;
  std::chrono::steady_clock::time_point phase_started_;
};

//! What the headless demo draws with: a GL context and an offscreen GlRenderer when one can be made (then
//! `context` is set), else a NullRenderer and, in `unavailable`, what each attempt reported.
struct HeadlessRenderer {
  std::unique_ptr<render::HeadlessContext> context;
  std::unique_ptr<render::Renderer> renderer;
  std::string unavailable;
};
HeadlessRenderer make_headless_renderer();

//! Where the demo keeps its project: <output>/<stem>-demo.scanpaint, made afresh each run.
std::filesystem::path demo_project_path(const DemoOptions& options);

//! Runs the whole demo with no window: a headless GL context when one can be made (else no renders),
//! then writes <output>/<stem>-painted.ply, .glb, the project (demo_project_path) and PNG renders from four sides
//! (-az000.png .. -az270.png). Prints what it did to `out`. Throws IoError or InvalidInput when the mesh cannot be
//! read, the output cannot be written or the session fails.
DemoReport run_headless_demo(const DemoOptions& options, std::ostream& out);

//! Prints the report's summary lines.
void print_report(const DemoReport& report, std::ostream& out);

}  // namespace scanpaint::app
