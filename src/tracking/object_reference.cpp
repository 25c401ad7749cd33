#include "tracking/object_reference.h"

#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint::tracking {

ObjectReference::ObjectReference(ObjectReferenceConfig config) : config_(config) {
  if (config_.stylus_station < 1 || config_.reference_station < 1 || config_.stylus_station == config_.reference_station) {
    throw InvalidInput("object reference: stylus station " + std::to_string(config_.stylus_station) +
                       " and reference station " + std::to_string(config_.reference_station) +
                       " must be different positive stations");
  }
  if (!(config_.max_reference_age_s > 0)) throw InvalidInput("object reference: max_reference_age_s must be > 0");
}

std::optional<PoseSample> ObjectReference::process(const PoseSample& sample) {
  if (sample.station == config_.reference_station) {
    current_ = RigidPose::of(sample);
    current_->orientation.normalize();
    current_t_s_ = sample.t_s;
    current_status_ = pose_status::device_code(sample.status);
    if (!anchor_) anchor_ = current_;
    return std::nullopt;
  }
  if (sample.station != config_.stylus_station || !current_) return std::nullopt;
  const RigidPose anchored = *anchor_ * (current_->inverse() * RigidPose::of(sample));
  PoseSample out = sample;
  out.position = anchored.position;
  out.orientation = anchored.orientation;
  out.status |= pose_status::kRelativeToReference;
  if (std::abs(sample.t_s - current_t_s_) > config_.max_reference_age_s) out.status |= pose_status::kReferenceStale;
  if (current_status_) out.status |= pose_status::kReferenceDeviceError;
  return out;
}

bool ObjectReference::anchor_to_current() {
  if (!current_) return false;
  anchor_ = current_;
  return true;
}

}  // namespace scanpaint::tracking
