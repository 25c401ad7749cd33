#pragma once
// A second sensor fixed to the object (the paper's §6). Registration and painting both use the stylus pose
// relative to the object's sensor, re-expressed in the tracker frame as it was when the anchor was taken:
//
//   stylus_anchored = reference_at_anchor ∘ reference_now⁻¹ ∘ stylus_now
//
// While the object and its sensor move together, stylus_anchored of a point touched on the object does not
// change, so one registration (made from anchored samples) stays valid however the object is moved.

#include <chrono>
#include <optional>

#include "tracking/pose.h"

namespace scanpaint::tracking {

struct ObjectReferenceConfig {
  int stylus_station = 1;
  int reference_station = 2;
  //! A reference sample older than this (by t_s) marks re-expressed samples kReferenceStale.
  double max_reference_age_s = 0.1;
};

class ObjectReference {
 public:
  //! Throws InvalidInput when the two stations are the same or not positive, or the age is not positive.
  explicit ObjectReference(ObjectReferenceConfig config = {});

  //! Feeds any sample. Reference samples update the reference pose (the first one becomes the anchor unless
  //! one was set) and yield nothing; stylus samples yield their anchored form once a reference pose is
  //! known, with pose_status::kRelativeToReference set; other stations and stylus samples before any
  //! reference yield nothing.
  std::optional<PoseSample> process(const PoseSample& sample);

  //! Uses the newest reference pose as the anchor from now on (e.g. before collecting registration samples).
  //! Returns false when no reference pose has arrived yet.
  bool anchor_to_current();
  void set_anchor(const RigidPose& reference_at_anchor) { anchor_ = reference_at_anchor; }
  std::optional<RigidPose> anchor() const { return anchor_; }
  std::optional<RigidPose> current_reference() const { return current_; }
  //! The stylus pose in the reference sensor's frame (no anchor involved).
  static RigidPose relative(const RigidPose& reference, const RigidPose& stylus) { return reference.inverse() * stylus; }

 private:
  ObjectReferenceConfig config_;
  std::optional<RigidPose> anchor_;
  std::optional<RigidPose> current_;
  double current_t_s_ = 0;
  std::uint32_t current_status_ = 0;
};

}  // namespace scanpaint::tracking
