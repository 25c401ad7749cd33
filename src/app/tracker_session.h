#pragma once
// The tracker panel's logic: one pose source at a time (a Fastrak on a serial port, the virtual Fastrak
// started from the panel, OpenTrack over UDP, a POSES.csv replay), drained once per frame, with its rate,
// sample age and latency, and recording to POSES.csv. No window here.

#include <chrono>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "session/project.h"
#include "tracking/pose_log.h"
#include "tracking/pose_source.h"
#include "tracking/virtual_fastrak.h"

namespace scanpaint::app {

//! spec: any source named as `scanpaint record --source` takes it (tracking/source_spec.h): OpenXR, VRPN,
//! ART DTrack, and the others by their spec.
enum class TrackerKind { fastrak, virtual_fastrak, opentrack, replay, spec };
const char* to_string(TrackerKind kind);

struct TrackerSettings {
  TrackerKind kind = TrackerKind::virtual_fastrak;
  //! The two roles the painter gives stations (StylusInput::set_tracker_stations): the stylus, and a sensor fixed
  //! to the object (none: the stylus as the tracker reports it). A Fastrak reads both stations; the virtual
  //! Fastrak has its stylus on station 1 and, with reference station 2, its object sensor on 2; OpenTrack
  //! sends one pose, as the stylus station.
  int stylus_station = 1;
  std::optional<int> reference_station;
  std::string serial_port = "/dev/ttyUSB0";
  int baud = 115200;
  std::string opentrack_address = "127.0.0.1";
  int opentrack_port = 4242;
  std::string replay_path;
  //! TrackerKind::spec: the source's spec, e.g. "openxr?stylus=mx-ink&object=waist", "vrpn:Tracker0@host".
  std::string source_spec = "openxr";
  double replay_speed = 1.0;
  bool replay_loop = false;
  //! The virtual Fastrak's hand (a scan of the surface by default) and its world.
  tracking::HandScript script = default_script();
  //! Object size for the virtual Fastrak: inches per mesh unit; 0 takes it from the mesh's units, or
  //! scales the object to 8 in across when those are unknown.
  double inches_per_mesh_unit = 0;
  double rate_hz = 120;
  double noise_in = 0.03;
  std::uint64_t seed = 1;
  //! The virtual Fastrak's second sensor, station 2, fixed to the object (paint/live_path.h takes the stylus
  //! relative to it; also there when reference_station is 2), and how its world moves the object (random
  //! jumps, a scripted turn and shift).
  bool reference_sensor = false;
  tracking::WorldOptions world;

  static tracking::HandScript default_script() {
    tracking::HandScript s;
    s.kind = tracking::HandScript::Kind::scan;
    s.scan_count = 600;
    return s;
  }
};

//! The panel's settings as a project keeps them: the device of the chosen source (the others' are not
//! kept) and the stations; units, tip offset and filter come from `base` (the project's).
session::TrackerSettings to_project_settings(const TrackerSettings& settings, const session::TrackerSettings& base);
//! A project's tracker settings for the panel (the panel's defaults and the project's stations for source
//! "none").
TrackerSettings from_project_settings(const session::TrackerSettings& project);

class TrackerSession {
 public:
  TrackerSession();
  ~TrackerSession();
  TrackerSession(const TrackerSession&) = delete;
  TrackerSession& operator=(const TrackerSession&) = delete;

  //! Stops any running source, then starts the configured one. The virtual Fastrak needs the mesh it plays
  //! the object of. Throws InvalidInput for unusable settings (stations the source cannot give among them),
  //! IoError when a device, socket or file cannot be opened (nothing is left running then).
  void start(const TrackerSettings& settings, const Mesh* mesh);
  //! Stops the source (and the virtual device); commits a recording in progress. Never throws.
  void stop() noexcept;
  bool running() const { return source_ != nullptr; }

  //! Takes every sample waiting (and records them when recording). The span is valid until the next call.
  std::span<const tracking::PoseSample> poll();
  //! Newest sample seen so far.
  const std::optional<tracking::PoseSample>& latest() const { return latest_; }

  //! "virtual fastrak /tmp/...: running", or "no tracker".
  std::string status_line() const;
  tracking::SourceStatus status() const;
  //! Samples per second over the last second.
  double rate_hz() const;
  //! Median age of the samples taken (received → taken), in milliseconds.
  double sample_age_ms() const;
  //! The device's own latency estimate plus the median sample age, in milliseconds.
  double latency_ms() const;
  LengthUnit units() const;

  //! Starts writing every polled sample to POSES.csv (atomically: it appears on stop_recording). Throws
  //! IoError when the temporary file cannot be made, InvalidInput when no source runs.
  void start_recording(const std::filesystem::path& path);
  //! Commits the recording; returns the number of samples written. Throws IoError.
  std::size_t stop_recording();
  bool recording() const { return recorder_ != nullptr; }
  std::size_t recorded() const;

  //! The virtual Fastrak's world (its hidden placement is the truth the demo checks against), or nullptr.
  const tracking::VirtualWorld* virtual_world() const { return world_.get(); }
  //! The virtual Fastrak's object size, inches per mesh unit, when it runs.
  std::optional<double> virtual_inches_per_mesh_unit() const { return virtual_inches_per_unit_; }
  //! True once the virtual Fastrak has played its whole script.
  bool virtual_script_finished() const;
  const std::string& last_error() const { return last_error_; }

 private:
  std::unique_ptr<tracking::VirtualFastrak> device_;
  std::shared_ptr<const tracking::VirtualWorld> world_;
  std::unique_ptr<tracking::PoseSource> source_;
  std::filesystem::path device_dir_;
  std::optional<double> virtual_inches_per_unit_;
  std::unique_ptr<tracking::PoseLogRecorder> recorder_;
  std::vector<tracking::PoseSample> fresh_;
  std::optional<tracking::PoseSample> latest_;
  std::deque<std::chrono::steady_clock::time_point> recent_;
  std::string last_error_;
};

}  // namespace scanpaint::app
