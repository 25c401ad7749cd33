#include "app/stylus_input.h"

#include <chrono>

namespace scanpaint::app {

StylusInput::StylusInput(Document& document, MessageLog& messages) : document_(document), messages_(messages) {
  document_.add_observer(this);
}

StylusInput::~StylusInput() { document_.remove_observer(this); }

void StylusInput::document_opened(Document& document) {
  live_.stroke_closed();
  // The project's stations (the tracker panel's choice), checked when it was read.
  const session::TrackerSettings& stations = *document.project_tracker();
  set_tracker_stations(stations.stylus_station, stations.reference_station);
  stylus_pose_.reset();
}

void StylusInput::tracker_samples(std::span<const tracking::PoseSample> samples) {
  RegistrationWizard* wizard = document_.wizard();
  if (!document_.has_mesh() || !wizard) return;
  paint::CallbackSink sink([this](const paint::BrushPose& pose) { return document_.paint(pose); },
                           [this] { document_.end_stroke(); });
  for (const tracking::PoseSample& raw : samples) {
    if (live_.config().reference_station && raw.station == *live_.config().reference_station) latest_reference_ = raw;
    const WizardStep step_now = wizard->step();
    const bool registration_starts = wizard->samples().empty() && wizard->pairs().empty() &&
                                     !wizard->pending_tracker_point() && press_count_ == 0;
    if ((step_now == WizardStep::collect || step_now == WizardStep::pairs) && registration_starts && raw.pressed &&
        raw.station == live_.config().stylus_station) {
      // The registration's samples and the paint after it share one anchor: the object's pose as the
      // registration starts.
      live_.anchor_to_current();
    }
    const paint::LiveStatus pause_before = live_.pause_status();
    const paint::StylusStep step = live_.stylus(raw);
    if (live_.pause_status() != pause_before) {
      // Said once per change, not per sample.
      if (live_.paused()) {
        messages_.warning(live_.pause_message());
      } else {
        messages_.info("painting resumed: the object's reference sensor reports again");
      }
    }
    if (paint::is_pause(step.status)) {
      // No registration sample, no paint, no stylus drawn: every frame but the object's would be wrong.
      live_.paint(step, wizard->mesh_from_tracker(), sink);
      stylus_pose_.reset();
      continue;
    }
    if (step.status != paint::LiveStatus::stylus) continue;
    // The stylus in the tracker frame (anchored to the object's sensor when there is one).
    const tracking::PoseSample& sample = *step.sample;
    const bool pressed = sample.pressed;
    const bool released = tracker_pressed_ && !pressed;
    tracker_pressed_ = pressed;
    if (step_now == WizardStep::collect && pressed) wizard->add_sample(sample.position);
    if (step_now == WizardStep::pairs) {
      // The tracker side of a pair: the mean of the positions while the button was held (the tip rests on
      // the object, so averaging takes out the tracker's noise).
      if (pressed) {
        press_sum_ += sample.position;
        ++press_count_;
      } else if (released && press_count_ > 0) {
        wizard->touch_tracker_point(press_sum_ / static_cast<double>(press_count_));
        press_sum_.setZero();
        press_count_ = 0;
      }
    }
    // The cursor's sample: extrapolated to the display time when prediction is on (painting never is).
    const tracking::PoseSample shown = cursor_prediction_ ? cursor_prediction_->predict(sample) : sample;
    if (!wizard->has_alignment()) continue;
    const Similarity& m = wizard->mesh_from_tracker();
    if (tracker_painting && step_now == WizardStep::done) {
      const paint::PaintStep painted = live_.paint(step, m, sink);
      if (painted.pose) stylus_pose_ = cursor_prediction_ ? paint::brush_pose(shown, m) : painted.pose;
    } else if (const auto pose = paint::brush_pose(shown, m)) {
      stylus_pose_ = pose;
    }
  }
}

bool StylusInput::set_tracker_stations(int stylus_station, std::optional<int> reference_station) {
  std::optional<paint::LivePath> live;
  try {
    paint::LiveConfig config = live_.config();
    config.stylus_station = stylus_station;
    config.reference_station = reference_station;
    live.emplace(config);  // throws for unusable stations before anything changes
  } catch (const std::exception& e) {
    messages_.error(std::string("tracker stations: ") + e.what());
    return false;
  }
  if (const session::TrackerSettings* kept = document_.project_tracker()) {
    // The project keeps the choice (journaled when it changes; opening a project sets what it holds).
    if (kept->stylus_station != stylus_station || kept->reference_station != reference_station) {
      session::TrackerSettings changed = *kept;
      changed.stylus_station = stylus_station;
      changed.reference_station = reference_station;
      if (!document_.set_project_tracker(changed)) return false;  // refused with a message, nothing changed
    }
  }
  if (live_.in_stroke()) document_.end_stroke();
  live_ = std::move(*live);
  latest_reference_.reset();
  tracker_pressed_ = false;
  press_sum_.setZero();
  press_count_ = 0;
  return true;
}

std::optional<tracking::PoseSample> StylusInput::sample_at(std::optional<paint::BrushPose> pose, bool pressed) const {
  const RegistrationWizard* wizard = document_.wizard();
  if (!document_.has_mesh() || !wizard || !wizard->has_alignment()) return std::nullopt;
  if (!pose && !pressed) pose = stylus_pose_;
  if (!pose) return std::nullopt;
  const Similarity tracker_from_mesh = wizard->mesh_from_tracker().inverse();
  tracking::PoseSample sample;
  sample.station = 1;
  sample.position = tracker_from_mesh.apply(pose->tip.cast<double>());
  sample.orientation = (tracker_from_mesh.rotation * pose->orientation.cast<double>()).normalized();
  sample.pressed = pressed;
  sample.received = std::chrono::steady_clock::now();
  return sample;
}

}  // namespace scanpaint::app
