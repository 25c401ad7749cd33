#pragma once
// Horn's closed-form absolute orientation with unit quaternions (J. Opt. Soc. Am. A 4(4), 1987), with
// uniform scale and optional weights, and the paper's rough alignment (§4.1: scale from the pairs,
// centroids aligned) as a separate step the app can show before refinement.

#include <span>

#include "core/mesh.h"
#include "core/transform.h"

namespace scanpaint::registration {

struct HornOptions {
  //! Solve for the scale; when false the result is rigid (scale 1).
  bool estimate_scale = true;
};

//! The similarity T minimizing sum_i w_i |T(from_i) - to_i|^2 (least squares in the `to` frame, like
//! Umeyama's method); weights empty means all 1. Throws InvalidInput, naming the problem, when the pairs
//! cannot determine a similarity: sizes differ, fewer than 3 pairs with positive weight, a non-finite
//! coordinate or weight, a negative weight, all points coincident, or collinear points (rotation about
//! their line undetermined).
Similarity horn_similarity(std::span<const Vec3d> from, std::span<const Vec3d> to, std::span<const double> weights = {},
                           const HornOptions& options = {});

//! The paper's rough alignment: the scale is the ratio of the pairs' spreads about their centroids, the
//! rotation is `rotation` (identity: the orientation is left to the user), and the translation puts the
//! centroid of `from` onto the centroid of `to`. Throws InvalidInput as horn_similarity (collinear pairs
//! are fine here; coincident ones are not).
Similarity rough_alignment(std::span<const Vec3d> from, std::span<const Vec3d> to, std::span<const double> weights = {},
                           const Eigen::Quaterniond& rotation = Eigen::Quaterniond::Identity());

}  // namespace scanpaint::registration
