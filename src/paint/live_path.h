#pragma once
// The live path: tracker samples become brush poses and strokes. The painter, `scanpaint replay` and the
// demo all paint through it, so that every pose source plugs in here and nowhere else.
//
//   brush_pose()       one stylus pose in the tracker frame → a brush pose in mesh coordinates, through
//                      mesh_from_tracker; nullopt when it is not finite (in the float the brush takes).
//   LivePath::stylus() a raw sample → the stylus sample to use: the stylus station only; with a reference
//                      station, re-expressed relative to the sensor fixed to the object
//                      (tracking/object_reference.h, the paper's §6), and held back (a pause) while that
//                      sensor's newest sample is missing, stale or in error; then the prediction hook.
//                      Registration samples are taken from here.
//   LivePath::paint()  press and release: a press opens a stroke, each held sample paints, a release or a
//                      pause closes it.
//
// Why a pause closes the stroke: the next usable sample may be far from the last one painted (the object
// moved meanwhile), and a sweep joining them would paint a line through where the stylus never was.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include "core/transform.h"
#include "paint/brush_volume.h"
#include "tracking/object_reference.h"
#include "tracking/pose.h"

namespace scanpaint::paint {

//! The brush pose of a stylus at `tip` with `orientation` (sensor → tracker; the stylus along +X), both in
//! the tracker frame: tip mapped by mesh_from_tracker, orientation turned by its rotation. nullopt when
//! the tip or orientation is not finite, before or after the conversion to float (a tip of 1e300).
std::optional<BrushPose> brush_pose(const Eigen::Vector3d& tip, const Eigen::Quaterniond& orientation,
                                    const Similarity& mesh_from_tracker);
//! As above, with the sample's force when it carries a reading (pose_status::kForce; otherwise force < 0).
inline std::optional<BrushPose> brush_pose(const tracking::PoseSample& sample, const Similarity& mesh_from_tracker) {
  std::optional<BrushPose> pose = brush_pose(sample.position, sample.orientation, mesh_from_tracker);
  if (pose && (sample.status & tracking::pose_status::kForce)) pose->force = sample.force;
  return pose;
}

//! Where a pose predictor plugs in (to paint where the stylus will be when the frame shows, hiding the
//! tracker's latency). It sees each usable stylus sample after the object reference, in the tracker frame.
class PosePredictor {
 public:
  virtual ~PosePredictor() = default;
  //! The sample to paint with in place of `sample` (same station, button and time stamp expected).
  virtual tracking::PoseSample predict(const tracking::PoseSample& sample) = 0;
  //! The samples stopped being continuous (a pause): forget the history.
  virtual void reset() {}
};

//! What the live path paints into: a canvas, a session, the painter.
class StrokeSink {
 public:
  virtual ~StrokeSink() = default;
  //! One sample of the current stroke (the first one opens it). False when it could not be painted: the
  //! next held sample then opens a new stroke.
  virtual bool paint(const BrushPose& pose) = 0;
  //! Closes the stroke in progress, if any (must be harmless without one).
  virtual void end_stroke() = 0;
};

//! A sink calling two callables: `paint(pose)` (its result, if any, converted to bool; void counts as
//! painted) and `end()`.
template <typename Paint, typename End>
class CallbackSink final : public StrokeSink {
 public:
  CallbackSink(Paint paint, End end) : paint_(std::move(paint)), end_(std::move(end)) {}
  bool paint(const BrushPose& pose) override {
    if constexpr (std::is_void_v<decltype(paint_(pose))>) {
      paint_(pose);
      return true;
    } else {
      return static_cast<bool>(paint_(pose));
    }
  }
  void end_stroke() override { end_(); }

 private:
  Paint paint_;
  End end_;
};

enum class LiveStatus {
  stylus,           //!< a usable stylus sample
  other_station,    //!< neither the stylus nor the reference station: ignored
  reference,        //!< a sample of the object's reference sensor: the object's pose was updated
  no_reference,     //!< pause: a stylus sample before any sample of the reference sensor
  reference_stale,  //!< pause: the reference sensor's newest sample is too old for this stylus sample
  reference_error,  //!< pause: the reference sensor's newest sample carried a device error code
  not_finite,       //!< the stylus pose maps to no finite brush pose: dropped (the stroke stays open)
};
const char* to_string(LiveStatus status);
inline bool is_pause(LiveStatus s) {
  return s == LiveStatus::no_reference || s == LiveStatus::reference_stale || s == LiveStatus::reference_error;
}

struct LiveConfig {
  int stylus_station = 1;
  //! The station of the sensor fixed to the object; unset: the stylus pose is used as the tracker reports it.
  std::optional<int> reference_station;
  //! A reference sample older than this (by t_s) than the stylus sample pauses painting.
  double max_reference_age_s = 0.1;
};

struct StylusStep {
  LiveStatus status = LiveStatus::other_station;
  //! When status is stylus: the sample to use (tracker frame; anchored when there is a reference station,
  //! and through the predictor when one is set).
  std::optional<tracking::PoseSample> sample;
};

struct PaintStep {
  LiveStatus status = LiveStatus::other_station;
  //! The brush pose (mesh coordinates) when status is stylus.
  std::optional<BrushPose> pose;
  bool started_stroke = false;  //!< this sample opened a stroke
  bool painted = false;         //!< sent to the sink, which painted it
  bool ended_stroke = false;    //!< this sample (a release or a pause) closed the stroke in progress
};

class LivePath {
 public:
  //! Throws InvalidInput when the stylus station is not positive, or with a reference station as
  //! ObjectReference does (the same station twice, not positive, a non-positive age).
  explicit LivePath(LiveConfig config = {});
  const LiveConfig& config() const { return config_; }

  //! First stage, for every raw sample of every station (see the top of this file). The object's
  //! reference sensor yields status reference; a pause yields its status and no sample.
  StylusStep stylus(const tracking::PoseSample& raw);
  //! Second stage, for a step of stylus(): its brush pose under mesh_from_tracker, painted into `sink`
  //! while the button is held. A pressed sample with no stroke open ends whatever the sink has open (a
  //! mouse stroke) and opens one; a released sample or a pause closes the open stroke; a non-finite pose
  //! is dropped with the stroke left open. Steps of other statuses change nothing. Exceptions of the sink
  //! propagate.
  PaintStep paint(const StylusStep& step, const Similarity& mesh_from_tracker, StrokeSink& sink);
  //! stylus() then paint(); `pressed` of the stylus samples is what opens and closes strokes.
  PaintStep feed(const tracking::PoseSample& raw, const Similarity& mesh_from_tracker, StrokeSink& sink);

  //! The sink's stroke was closed from elsewhere (the mouse, undo, a save): the next held sample opens a new one.
  void stroke_closed() { in_stroke_ = false; }
  bool in_stroke() const { return in_stroke_; }
  //! Strokes opened so far.
  std::size_t strokes() const { return strokes_; }

  bool has_reference() const { return reference_.has_value(); }
  //! The anchor from now on is the reference sensor's newest pose (the registration wizard, before it
  //! collects samples: registration and painting then share one frame). False without a reference station
  //! or before its first sample.
  bool anchor_to_current();
  const tracking::ObjectReference* object_reference() const { return reference_ ? &*reference_ : nullptr; }

  //! nullptr: none (the default).
  void set_predictor(std::shared_ptr<PosePredictor> predictor) { predictor_ = std::move(predictor); }

  //! Whether the newest stylus sample was held back, and why in words ("painting paused: ..."); the message
  //! is empty while painting is not paused.
  bool paused() const { return paused_; }
  //! The kind of the current pause (no_reference, reference_stale, reference_error); stylus when not paused.
  LiveStatus pause_status() const { return pause_status_; }
  const std::string& pause_message() const { return pause_message_; }
  //! Stylus samples held back by pauses so far.
  std::size_t paused_samples() const { return paused_samples_; }

 private:
  void set_pause(LiveStatus status, const tracking::PoseSample& raw);

  LiveConfig config_;
  std::optional<tracking::ObjectReference> reference_;
  std::shared_ptr<PosePredictor> predictor_;
  bool in_stroke_ = false;
  std::size_t strokes_ = 0;
  bool paused_ = false;
  LiveStatus pause_status_ = LiveStatus::stylus;
  std::string pause_message_;
  std::size_t paused_samples_ = 0;
  double reference_last_t_s_ = 0;
};

}  // namespace scanpaint::paint
