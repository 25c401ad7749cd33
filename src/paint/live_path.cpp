#include "paint/live_path.h"

#include <cmath>
#include <cstdio>

#include "core/errors.h"

namespace scanpaint::paint {

std::optional<BrushPose> brush_pose(const Eigen::Vector3d& tip, const Eigen::Quaterniond& orientation,
                                    const Similarity& mesh_from_tracker) {
  if (!tip.allFinite() || !orientation.coeffs().allFinite()) return std::nullopt;
  BrushPose pose;
  pose.tip = mesh_from_tracker.apply(tip).cast<float>();
  pose.orientation = (mesh_from_tracker.rotation * orientation).normalized().cast<float>();
  // A zero quaternion normalizes to NaN; a huge tip overflows the float.
  if (!pose.tip.allFinite() || !pose.orientation.coeffs().allFinite()) return std::nullopt;
  return pose;
}

const char* to_string(LiveStatus status) {
  switch (status) {
    case LiveStatus::stylus:
      return "stylus";
    case LiveStatus::other_station:
      return "other station";
    case LiveStatus::reference:
      return "reference";
    case LiveStatus::no_reference:
      return "no reference";
    case LiveStatus::reference_stale:
      return "reference stale";
    case LiveStatus::reference_error:
      return "reference error";
    case LiveStatus::not_finite:
      return "not finite";
  }
  return "?";
}

LivePath::LivePath(LiveConfig config) : config_(config) {
  if (config_.stylus_station < 1)
    throw InvalidInput("live path: the stylus station must be positive, not " + std::to_string(config_.stylus_station));
  if (config_.reference_station) {
    tracking::ObjectReferenceConfig reference;
    reference.stylus_station = config_.stylus_station;
    reference.reference_station = *config_.reference_station;
    reference.max_reference_age_s = config_.max_reference_age_s;
    reference_.emplace(reference);
  }
}

void LivePath::set_pause(LiveStatus status, const tracking::PoseSample& raw) {
  paused_ = true;
  pause_status_ = status;
  ++paused_samples_;
  const int station = *config_.reference_station;
  char text[200];
  switch (status) {
    case LiveStatus::no_reference:
      std::snprintf(text, sizeof text,
                    "painting paused: the object's reference sensor (station %d) has sent no sample yet", station);
      break;
    case LiveStatus::reference_stale: {
      const double age = raw.t_s - reference_last_t_s_;
      std::snprintf(text, sizeof text,
                    "painting paused: the object's reference sensor (station %d) last reported %.3f s before the "
                    "stylus (at most %.3f s allowed)",
                    station, age, config_.max_reference_age_s);
      break;
    }
    default:
      std::snprintf(text, sizeof text,
                    "painting paused: the object's reference sensor (station %d) reports a device error", station);
      break;
  }
  pause_message_ = text;
}

StylusStep LivePath::stylus(const tracking::PoseSample& raw) {
  StylusStep step;
  if (reference_ && raw.station == *config_.reference_station) {
    reference_->process(raw);
    reference_last_t_s_ = raw.t_s;
    step.status = LiveStatus::reference;
    return step;
  }
  if (raw.station != config_.stylus_station) return step;
  tracking::PoseSample sample = raw;
  if (reference_) {
    const std::optional<tracking::PoseSample> anchored = reference_->process(raw);
    if (!anchored) {
      step.status = LiveStatus::no_reference;
    } else if (anchored->status & tracking::pose_status::kReferenceStale) {
      step.status = LiveStatus::reference_stale;
    } else if (anchored->status & tracking::pose_status::kReferenceDeviceError) {
      step.status = LiveStatus::reference_error;
    }
    if (is_pause(step.status)) {
      if (!paused_ && predictor_) predictor_->reset();
      set_pause(step.status, raw);
      return step;
    }
    sample = *anchored;
  }
  paused_ = false;
  pause_status_ = LiveStatus::stylus;
  pause_message_.clear();
  step.status = LiveStatus::stylus;
  step.sample = predictor_ ? predictor_->predict(sample) : sample;
  return step;
}

PaintStep LivePath::paint(const StylusStep& step, const Similarity& mesh_from_tracker, StrokeSink& sink) {
  PaintStep out;
  out.status = step.status;
  if (is_pause(step.status)) {
    if (in_stroke_) {
      sink.end_stroke();
      in_stroke_ = false;
      out.ended_stroke = true;
    }
    return out;
  }
  if (step.status != LiveStatus::stylus || !step.sample) return out;
  const tracking::PoseSample& s = *step.sample;
  if (!s.pressed) {
    if (in_stroke_) {
      sink.end_stroke();
      in_stroke_ = false;
      out.ended_stroke = true;
    }
    out.pose = brush_pose(s, mesh_from_tracker);
    if (!out.pose) out.status = LiveStatus::not_finite;
    return out;
  }
  out.pose = brush_pose(s, mesh_from_tracker);
  if (!out.pose) {
    out.status = LiveStatus::not_finite;
    return out;
  }
  if (!in_stroke_) {
    sink.end_stroke();  // whatever else the sink had open (a mouse stroke) ends before this one
    ++strokes_;
    out.started_stroke = true;
  }
  in_stroke_ = sink.paint(*out.pose);
  out.painted = in_stroke_;
  return out;
}

PaintStep LivePath::feed(const tracking::PoseSample& raw, const Similarity& mesh_from_tracker, StrokeSink& sink) {
  return paint(stylus(raw), mesh_from_tracker, sink);
}

bool LivePath::anchor_to_current() { return reference_ && reference_->anchor_to_current(); }

}  // namespace scanpaint::paint
