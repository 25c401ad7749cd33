#pragma once
// The registration wizard (paper §4.1, its four steps plus ours):
//   1. collect  samples of the surface by running the stylus over the object (button held);
//   2. pairs    three or more correspondence pairs: click a point on the mesh, touch it with the stylus;
//   3. rough    the paper's rough alignment (scale and centroids from the pairs), or Horn's full solution;
//   4. refine   hand refinement by dragging the samples with the mouse;
//   5. icp      Besl's ICP of the samples to the surface; residuals shown as colours on the samples.
// Auto aligns with no pairs (the scale from the units, or from the object size the user gives). The result
// is saved and loaded as REG.json. No window here: the panels and the tests drive it.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/transform.h"
#include "registration/icp.h"
#include "registration/pairs_csv.h"
#include "registration/registration_file.h"

namespace scanpaint::app {

enum class WizardStep { collect, pairs, rough, refine, icp, done };
const char* to_string(WizardStep step);

class RegistrationWizard {
 public:
  //! Keeps a reference to the mesh (its spatial index is built on first use).
  explicit RegistrationWizard(const Mesh& mesh);
  ~RegistrationWizard();

  WizardStep step() const { return step_; }
  void go_to(WizardStep step) { step_ = step; }
  //! Forgets samples, pairs and the result.
  void reset();

  // Step 1.
  void add_sample(const Vec3d& tracker_point);
  const std::vector<Vec3d>& samples() const { return samples_; }
  void clear_samples();

  // Step 2. A pair is a mesh point picked with the mouse and the tracker point touched with the stylus,
  // in either order; the second completes it.
  void pick_mesh_point(const Vec3d& mesh_point);
  void touch_tracker_point(const Vec3d& tracker_point);
  const std::vector<registration::CorrespondencePair>& pairs() const { return pairs_; }
  const std::optional<Vec3d>& pending_mesh_point() const { return pending_mesh_; }
  const std::optional<Vec3d>& pending_tracker_point() const { return pending_tracker_; }
  void remove_last_pair();

  // Step 3. Throw InvalidInput as horn.h when the pairs cannot determine the alignment.
  //! The paper's rough alignment: scale and centroids from the pairs, orientation kept from the current one.
  void rough_align();
  //! Horn's closed form on the pairs (rotation as well).
  void horn_align();

  // Step 4: hand refinement, in mesh coordinates, applied after the current alignment.
  void translate(const Vec3d& delta_mesh);
  //! Turns the samples about their centroid (mesh coordinates).
  void rotate(const Eigen::Quaterniond& rotation);

  // Step 5.
  //! ICP from the current alignment. Throws InvalidInput for fewer than 3 samples.
  void run_icp();
  //! Alignment with no pairs: coarse search then ICP, on the samples left after screening (non-finite and
  //! far-off samples are left out and said so in the record's warnings). The scale is mesh units per
  //! tracker unit; throws InvalidInput when it is not positive, or when the samples are too few or lie at
  //! one point, on a line or in a plane. When two or more clearly different orientations fit about equally
  //! well (a symmetric object) nothing is applied and AmbiguousAlignment is thrown, unless accept_ambiguous:
  //! the result waits in pending_ambiguous() until accept_ambiguous() applies it or pairs are used.
  void run_auto(double mesh_units_per_tracker_unit, bool accept_ambiguous = false);
  //! The ambiguous automatic alignment that was refused, if any (cleared by any other alignment).
  bool has_pending_ambiguous() const { return pending_ambiguous_.has_value(); }
  //! The refused alignment's confidence and the message naming the ambiguity (what the panel shows beside
  //! its Accept button); nullopt when there is none.
  std::optional<double> pending_ambiguous_confidence() const;
  const std::string& pending_ambiguous_message() const;
  //! Applies the refused ambiguous alignment (its best guess, then ICP); the record says ambiguous with its
  //! confidence. Throws InvalidInput when there is none.
  void accept_ambiguous();

  //! The current alignment (identity until something set it).
  const Similarity& mesh_from_tracker() const { return mesh_from_tracker_; }
  //! Set directly (a loaded registration, a known placement).
  void set_mesh_from_tracker(const Similarity& transform);
  //! True once an alignment was computed or loaded.
  bool has_alignment() const { return has_alignment_; }
  //! After ICP, auto or load: the full record.
  const std::optional<registration::RegistrationRecord>& record() const { return record_; }

  //! The samples in mesh coordinates under the current alignment.
  std::vector<Vec3f> samples_in_mesh() const;
  //! Per sample: purple (paper plate 2) until ICP ran; then green → yellow → red by distance to the surface
  //! relative to the ICP's inlier distance, grey for rejected samples.
  std::vector<Rgba8> sample_colors() const;
  //! Distances to the surface (mesh units) after the last ICP, empty before.
  const std::vector<double>& residuals() const { return residuals_; }

  //! Throws IoError naming the path.
  void save(const std::filesystem::path& path, LengthUnit tracker_units, LengthUnit mesh_units) const;
  void load(const std::filesystem::path& path);
  //! Takes a registration as load() does (a project's, a recovered one).
  void set_record(registration::RegistrationRecord record);

 private:
  const registration::Registrar& registrar();
  Vec3d samples_centroid_mesh() const;
  void after_refinement(const registration::IcpResult& result, const std::string& method, double elapsed_ms);
  struct PendingAuto;
  void apply_auto(const PendingAuto& pending);

  const Mesh& mesh_;
  std::unique_ptr<registration::Registrar> registrar_;
  WizardStep step_ = WizardStep::collect;
  std::vector<Vec3d> samples_;
  std::vector<registration::CorrespondencePair> pairs_;
  std::optional<Vec3d> pending_mesh_, pending_tracker_;
  Similarity mesh_from_tracker_;
  bool has_alignment_ = false;
  std::optional<registration::RegistrationRecord> record_;
  std::vector<double> residuals_;
  double inlier_distance_ = 0;
  struct PendingAuto {
    std::vector<std::size_t> kept_index;  //!< samples used (after screening)
    Similarity coarse;
    double confidence = 0;
    bool ambiguous = false;
    std::string message;  //!< ambiguity_message() of the search, when ambiguous
    std::size_t rejected = 0;
    std::vector<std::string> warnings;
    double elapsed_ms = 0;
    std::size_t sample_count = 0;  //!< samples_.size() when it was found
  };
  std::optional<PendingAuto> pending_ambiguous_;
};

}  // namespace scanpaint::app
