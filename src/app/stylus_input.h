#pragma once
// The tracked stylus in the painter: a frame's tracker samples through the live path (paint/live_path.h)
// into the registration wizard (samples, pairs) and, once registered, into paint on the document; the
// stylus and reference stations; the cursor drawn at the tip (predicted to the display time when asked).
// Samples are in the source's units and the tracker frame; the wizard's alignment maps them.

#include <optional>
#include <span>
#include <string>

#include "app/document.h"
#include "app/message_log.h"
#include "paint/brush.h"
#include "paint/live_path.h"
#include "tracking/pose.h"
#include "tracking/pose_prediction.h"

namespace scanpaint::app {

struct TrackerStats {
  std::string source;  //!< name and status, empty without a tracker
  double rate_hz = 0;
  double sample_age_ms = 0;
  double latency_ms = 0;
};

class StylusInput final : private DocumentObserver {
 public:
  //! Both must outlive the input.
  StylusInput(Document& document, MessageLog& messages);
  ~StylusInput() override;
  StylusInput(const StylusInput&) = delete;
  StylusInput& operator=(const StylusInput&) = delete;

  //! Feeds a frame's samples through the live path: collected as registration samples in step 1, averaged
  //! over a button press as the tracker side of a pair in step 2, painted with while the button is held
  //! once registered. With a reference station every one of them is taken relative to the object's sensor,
  //! anchored when the registration starts (its first sample or pair), so the object may be moved after
  //! registering; while that sensor's sample is missing or stale nothing is collected or painted, and a
  //! warning says so (live_path().pause_message()).
  void tracker_samples(std::span<const tracking::PoseSample> samples);
  //! The stylus station (1 by default) and the station of a sensor fixed to the object (none by default:
  //! the stylus as the tracker reports it). The project keeps them in its tracker settings (journaled), and
  //! opening a project sets the ones it holds. Ends a tracker stroke in progress; the reference is anchored
  //! anew. False, with an error message, when they are not two different positive stations (or the project
  //! refuses them: a station above 64).
  bool set_tracker_stations(int stylus_station, std::optional<int> reference_station);
  const paint::LivePath& live_path() const { return live_; }
  //! The newest sample of the reference station (the object's sensor) as the tracker delivered it (tracker
  //! frame, not anchored); nullopt without a reference station or before its first sample. The projector
  //! places the object by it (projector_output.h).
  const std::optional<tracking::PoseSample>& latest_reference_sample() const { return latest_reference_; }
  //! Paint with the tracker (once registered) while its button is held.
  bool tracker_painting = true;
  void set_tracker_stats(const TrackerStats& stats) { tracker_stats_ = stats; }
  const TrackerStats& tracker_stats() const { return tracker_stats_; }
  //! The stylus pose in mesh coordinates from the newest sample, once registered: the brush cursor. With
  //! cursor prediction on, the sample extrapolated to when the frame is shown (tracking/pose_prediction.h);
  //! paint always lands where the stylus was measured.
  const std::optional<paint::BrushPose>& stylus_pose() const { return stylus_pose_; }
  //! Cursor prediction (off by default; `scanpaint paint` turns it on with a 20 ms horizon). Throws as
  //! validate_prediction_config.
  void set_cursor_prediction(std::optional<tracking::PredictionConfig> config) {
    cursor_prediction_.reset();
    if (config) cursor_prediction_.emplace(*config);
  }
  bool cursor_prediction() const { return cursor_prediction_.has_value(); }
  //! The sample a tracker would deliver (station 1, tip offset applied, tracker frame and units) with the
  //! stylus at `pose` (mesh coordinates) mapped back through the registration: the scripted stand-in for a
  //! live stylus. Without a pose a released sample keeps the newest stylus pose; nullopt for a pressed one,
  //! and with no registration.
  std::optional<tracking::PoseSample> sample_at(std::optional<paint::BrushPose> pose, bool pressed) const;

 private:
  void document_opened(Document&) override;
  void strokes_closed(Document&) override { live_.stroke_closed(); }

  Document& document_;
  MessageLog& messages_;
  bool tracker_pressed_ = false;
  //! Samples to brush poses and strokes, through the object's reference sensor when there is one.
  paint::LivePath live_;
  Vec3d press_sum_ = Vec3d::Zero();
  std::size_t press_count_ = 0;
  std::optional<paint::BrushPose> stylus_pose_;
  std::optional<tracking::PosePrediction> cursor_prediction_;
  std::optional<tracking::PoseSample> latest_reference_;
  TrackerStats tracker_stats_;
};

}  // namespace scanpaint::app
