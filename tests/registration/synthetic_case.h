#pragma once
// The registration test case of issue 3, made in code: the bunny (metres) placed in a hidden similarity
// frame (metres to inches, a rotation, an offset of tens of inches), 3,000 samples drawn uniformly by area
// with 0.03 in Gaussian noise, 2% of them lifted off the surface along the normal, and four well-spread
// vertices as correspondence pairs with 0.1 in error. Shared by the tests and the benchmark.
//
// "0.03 in Gaussian noise" is read as the Fastrak's accuracy figure (paper §4.4): an isotropic Gaussian
// whose 3-D RMS length is 0.03 in, i.e. 0.03/sqrt(3) in per axis. With 0.03 in per axis instead, the
// Cramer-Rao bound for the rotation from 3,000 samples of this bunny is 0.060 degrees RMS, so about one
// trial in ten exceeds the 0.1 degrees whatever the estimator (icp_test checks that ours sits at
// that bound).

#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/mesh.h"
#include "core/transform.h"
#include "registration/pairs_csv.h"

namespace scanpaint::test {

struct SyntheticCase {
  Similarity mesh_from_tracker;               //!< the hidden truth
  std::vector<Vec3d> samples_tracker;         //!< noisy, some lifted
  std::vector<Vec3d> surface_points_tracker;  //!< the same samples before noise and lifting
  std::vector<Vec3d> surface_normals_mesh;    //!< the surface normal at each, mesh frame
  std::vector<bool> lifted;                   //!< samples moved off the surface
  std::vector<registration::CorrespondencePair> pairs;
  std::vector<std::uint32_t> pair_vertices;  //!< the mesh vertex of each pair
  double mesh_diagonal = 0;                  //!< metres
};

struct SyntheticOptions {
  std::size_t sample_count = 3000;
  //! RMS length of the 3-D noise vector; each axis gets noise_in / sqrt(3).
  double noise_in = 0.03;
  double lifted_fraction = 0.02;
  double lift_min_in = 0.25, lift_max_in = 1.5;
  double pair_error_in = 0.1;
};

//! glmark2's bunny is normalized to [-1, 1]; scaled to the extent of bun_zipper (0.1557 m wide) so that
//! it can stand for the paper's bunny in metres. Throws std::runtime_error if the extent is not that of
//! glmark2's bunny.
Mesh glmark2_bunny_in_metres(const std::filesystem::path& path);

//! The case for a given hidden rotation (tracker to mesh) and seed.
SyntheticCase make_synthetic_case(const Mesh& mesh_metres, const Eigen::Quaterniond& mesh_from_tracker_rotation,
                                  std::uint64_t seed, const SyntheticOptions& options = {});

struct RegistrationError {
  double rotation_deg = 0;
  double scale_relative = 0;
  //! Mean distance between the surface points mapped by the estimate and by the truth, / mesh diagonal.
  double mean_displacement_relative = 0;
};

RegistrationError registration_error(const SyntheticCase& c, const Similarity& estimate);
//! Issue 3's tolerances: 0.1 degrees, 0.2% scale, 0.07% of the diagonal.
bool within_tolerance(const RegistrationError& e);

Eigen::Quaterniond random_rotation(std::uint64_t seed);

//! A closed cylinder about +Z (caps fanned from their centres), `segments` around, `rings` along, centred
//! at the origin. Symmetric under every turn about its axis and a half-turn about any diameter.
Mesh closed_cylinder(int segments, int rings, float radius, float height);

//! `count` wild samples (tracker glitches) at `distance` from the samples' centroid in random directions,
//! put at random positions among the samples; returns the positions (indices) they took.
std::vector<std::size_t> add_wild_samples(std::vector<Vec3d>& samples, std::size_t count, double distance,
                                          std::uint64_t seed);

}  // namespace scanpaint::test
