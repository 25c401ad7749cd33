#include "app/registration_wizard.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/errors.h"
#include "registration/coarse_alignment.h"
#include "registration/horn.h"
#include "registration/sample_screening.h"

namespace scanpaint::app {

const char* to_string(WizardStep step) {
  switch (step) {
    case WizardStep::collect:
      return "1. collect samples";
    case WizardStep::pairs:
      return "2. correspondence pairs";
    case WizardStep::rough:
      return "3. rough alignment";
    case WizardStep::refine:
      return "4. hand refinement";
    case WizardStep::icp:
      return "5. ICP";
    case WizardStep::done:
      return "registered";
  }
  return "?";
}

RegistrationWizard::RegistrationWizard(const Mesh& mesh) : mesh_(mesh) {}
RegistrationWizard::~RegistrationWizard() = default;

const registration::Registrar& RegistrationWizard::registrar() {
  if (!registrar_) registrar_ = std::make_unique<registration::Registrar>(mesh_);
  return *registrar_;
}

void RegistrationWizard::reset() {
  pending_ambiguous_.reset();
  step_ = WizardStep::collect;
  samples_.clear();
  pairs_.clear();
  pending_mesh_.reset();
  pending_tracker_.reset();
  mesh_from_tracker_ = {};
  has_alignment_ = false;
  record_.reset();
  residuals_.clear();
}

void RegistrationWizard::add_sample(const Vec3d& tracker_point) {
  if (!tracker_point.allFinite()) return;  // a device glitch is not a sample
  samples_.push_back(tracker_point);
  residuals_.clear();
}

void RegistrationWizard::clear_samples() {
  samples_.clear();
  residuals_.clear();
}

void RegistrationWizard::pick_mesh_point(const Vec3d& mesh_point) {
  if (pending_tracker_) {
    pairs_.push_back({mesh_point, *pending_tracker_});
    pending_tracker_.reset();
  } else {
    pending_mesh_ = mesh_point;
  }
}

void RegistrationWizard::touch_tracker_point(const Vec3d& tracker_point) {
  if (!tracker_point.allFinite()) return;
  if (pending_mesh_) {
    pairs_.push_back({*pending_mesh_, tracker_point});
    pending_mesh_.reset();
  } else {
    pending_tracker_ = tracker_point;
  }
}

void RegistrationWizard::remove_last_pair() {
  if (pending_mesh_ || pending_tracker_) {
    pending_mesh_.reset();
    pending_tracker_.reset();
  } else if (!pairs_.empty()) {
    pairs_.pop_back();
  }
}

namespace {
void split_pairs(const std::vector<registration::CorrespondencePair>& pairs, std::vector<Vec3d>& tracker, std::vector<Vec3d>& mesh) {
  for (const registration::CorrespondencePair& p : pairs) {
    tracker.push_back(p.tracker);
    mesh.push_back(p.mesh);
  }
}
}  // namespace

void RegistrationWizard::rough_align() {
  pending_ambiguous_.reset();
  std::vector<Vec3d> tracker, mesh;
  split_pairs(pairs_, tracker, mesh);
  mesh_from_tracker_ =
      registration::rough_alignment(tracker, mesh, {}, has_alignment_ ? mesh_from_tracker_.rotation : Eigen::Quaterniond::Identity());
  has_alignment_ = true;
  residuals_.clear();
  step_ = WizardStep::refine;
}

void RegistrationWizard::horn_align() {
  pending_ambiguous_.reset();
  std::vector<Vec3d> tracker, mesh;
  split_pairs(pairs_, tracker, mesh);
  mesh_from_tracker_ = registration::horn_similarity(tracker, mesh);
  has_alignment_ = true;
  residuals_.clear();
  step_ = WizardStep::refine;
}

Vec3d RegistrationWizard::samples_centroid_mesh() const {
  Vec3d sum = Vec3d::Zero();
  for (const Vec3d& s : samples_) sum += mesh_from_tracker_.apply(s);
  return samples_.empty() ? Vec3d::Zero() : Vec3d(sum / static_cast<double>(samples_.size()));
}

void RegistrationWizard::translate(const Vec3d& delta_mesh) {
  if (!delta_mesh.allFinite()) throw InvalidInput("hand translation is not finite");
  mesh_from_tracker_.translation += delta_mesh;
  has_alignment_ = true;
  residuals_.clear();
}

void RegistrationWizard::rotate(const Eigen::Quaterniond& rotation) {
  if (!rotation.coeffs().allFinite() || std::abs(rotation.norm() - 1.0) > 1e-6)
    throw InvalidInput("hand rotation is not a unit quaternion");
  // p' = R (p - c) + c applied after the current transform.
  const Vec3d c = samples_centroid_mesh();
  Similarity turn;
  turn.rotation = rotation;
  turn.translation = c - rotation * c;
  mesh_from_tracker_ = turn * mesh_from_tracker_;
  has_alignment_ = true;
  residuals_.clear();
}

void RegistrationWizard::set_mesh_from_tracker(const Similarity& transform) {
  mesh_from_tracker_ = transform;
  has_alignment_ = true;
  residuals_.clear();
}

void RegistrationWizard::after_refinement(const registration::IcpResult& result, const std::string& method, double elapsed_ms) {
  mesh_from_tracker_ = result.mesh_from_tracker;
  has_alignment_ = true;
  inlier_distance_ = result.inlier_distance;
  registration::RegistrationRecord record;
  record.mesh_from_tracker = result.mesh_from_tracker;
  record.rms = result.rms;
  record.inlier_fraction = result.inlier_fraction;
  record.iterations = result.iterations;
  record.converged = result.converged;
  record.method = method;
  record.timings_ms["icp"] = elapsed_ms;
  record_ = record;
  step_ = WizardStep::done;
}

void RegistrationWizard::run_icp() {
  pending_ambiguous_.reset();
  if (samples_.size() < 3)
    throw InvalidInput("ICP needs at least 3 samples, there are " + std::to_string(samples_.size()));
  const auto t0 = std::chrono::steady_clock::now();
  const Similarity start = has_alignment_ ? mesh_from_tracker_ : Similarity{};
  const registration::IcpResult result = registrar().icp(samples_, start, {}, &residuals_);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  after_refinement(result, pairs_.empty() ? "hand+icp" : "pairs+icp", ms);
}

void RegistrationWizard::run_auto(double mesh_units_per_tracker_unit, bool accept_ambiguous) {
  if (!(mesh_units_per_tracker_unit > 0) || !std::isfinite(mesh_units_per_tracker_unit))
    throw InvalidInput("automatic alignment needs a positive scale (mesh units per tracker unit), got " +
                       std::to_string(mesh_units_per_tracker_unit));
  pending_ambiguous_.reset();
  const auto t0 = std::chrono::steady_clock::now();
  const registration::ScreenedSamples screened = registration::screen_samples(samples_);
  // The tracker's units are not known here, so neither is its noise: only the relative thickness test of
  // coarse_align applies to flat sample sets.
  const registration::CoarseResult coarse = registration::coarse_align(registrar(), screened.kept, mesh_units_per_tracker_unit);
  PendingAuto found;
  found.kept_index = screened.kept_index;
  found.coarse = coarse.mesh_from_tracker;
  found.confidence = coarse.confidence;
  found.ambiguous = coarse.ambiguous;
  if (coarse.ambiguous) found.message = registration::ambiguity_message(coarse);
  found.rejected = screened.rejected();
  found.warnings = screened.warnings;
  found.warnings.insert(found.warnings.end(), coarse.warnings.begin(), coarse.warnings.end());
  found.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  found.sample_count = samples_.size();
  if (coarse.ambiguous && !accept_ambiguous) {
    pending_ambiguous_ = std::move(found);
    throw registration::AmbiguousAlignment(registration::ambiguity_message(coarse) + ", or accept the best guess; nothing was applied");
  }
  apply_auto(found);
}

std::optional<double> RegistrationWizard::pending_ambiguous_confidence() const {
  if (!pending_ambiguous_) return std::nullopt;
  return pending_ambiguous_->confidence;
}

const std::string& RegistrationWizard::pending_ambiguous_message() const {
  static const std::string none;
  return pending_ambiguous_ ? pending_ambiguous_->message : none;
}

void RegistrationWizard::accept_ambiguous() {
  if (!pending_ambiguous_) throw InvalidInput("there is no ambiguous automatic alignment to accept");
  if (pending_ambiguous_->sample_count != samples_.size()) {
    pending_ambiguous_.reset();
    throw InvalidInput("the samples changed since the ambiguous automatic alignment: run Auto again");
  }
  const PendingAuto pending = std::move(*pending_ambiguous_);
  pending_ambiguous_.reset();
  apply_auto(pending);
}

void RegistrationWizard::apply_auto(const PendingAuto& pending) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Vec3d> kept;
  kept.reserve(pending.kept_index.size());
  for (const std::size_t i : pending.kept_index) kept.push_back(samples_[i]);
  std::vector<double> kept_residuals;
  const registration::IcpResult result = registrar().icp(kept, pending.coarse, {}, &kept_residuals);
  // Residuals per sample as collected: the left-out ones are shown as rejected.
  residuals_.assign(samples_.size(), std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < pending.kept_index.size(); ++k) residuals_[pending.kept_index[k]] = kept_residuals[k];
  const double ms = pending.elapsed_ms +
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  after_refinement(result, "auto+icp", ms);
  record_->confidence = pending.confidence;
  record_->ambiguous = pending.ambiguous;
  record_->rejected_samples = pending.rejected;
  record_->warnings = pending.warnings;
}

std::vector<Vec3f> RegistrationWizard::samples_in_mesh() const {
  std::vector<Vec3f> out;
  out.reserve(samples_.size());
  for (const Vec3d& s : samples_) out.push_back(mesh_from_tracker_.apply(s).cast<float>());
  return out;
}

std::vector<Rgba8> RegistrationWizard::sample_colors() const {
  constexpr Rgba8 kPurple{170, 60, 220, 255};
  std::vector<Rgba8> colors(samples_.size(), kPurple);
  if (residuals_.size() != samples_.size() || !(inlier_distance_ > 0)) return colors;
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    const double d = residuals_[i];
    if (!std::isfinite(d) || d > inlier_distance_) {
      colors[i] = {128, 128, 128, 255};
      continue;
    }
    // 0 → green, half the inlier distance → yellow, the inlier distance → red.
    const double t = std::clamp(d / inlier_distance_, 0.0, 1.0);
    const auto r = static_cast<std::uint8_t>(std::lround(255 * std::min(1.0, 2 * t)));
    const auto g = static_cast<std::uint8_t>(std::lround(255 * std::min(1.0, 2 * (1 - t))));
    colors[i] = {r, g, 0, 255};
  }
  return colors;
}

void RegistrationWizard::save(const std::filesystem::path& path, LengthUnit tracker_units,
                              LengthUnit mesh_units) const {
  registration::RegistrationRecord record = record_.value_or(registration::RegistrationRecord{});
  if (!record_) {
    record.mesh_from_tracker = mesh_from_tracker_;
    record.method = "hand";
  }
  record.tracker_units = tracker_units;
  record.mesh_units = mesh_units;
  if (const auto m = metres_per_unit(tracker_units)) record.rms_mm = record.rms * *m * 1000.0;
  registration::write_registration(record, path);
}

void RegistrationWizard::load(const std::filesystem::path& path) { set_record(registration::read_registration(path)); }

void RegistrationWizard::set_record(registration::RegistrationRecord record) {
  pending_ambiguous_.reset();
  mesh_from_tracker_ = record.mesh_from_tracker;
  has_alignment_ = true;
  residuals_.clear();
  record_ = std::move(record);
  step_ = WizardStep::done;
}

}  // namespace scanpaint::app
