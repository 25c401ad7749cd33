#pragma once
// Independent checks of an atlas, for the atlas tests: each computed from the UVs alone, by brute force.

#include <string>
#include <vector>

#include "atlas/atlas.h"
#include "core/mesh.h"

namespace scanpaint::atlas::test {

struct ValidityReport {
  std::size_t flipped = 0;          //!< faces of non-zero area whose UV triangle is not counter-clockwise
  std::size_t overlapping_pairs = 0;  //!< pairs of UV triangles whose interiors overlap (separating axes)
  std::size_t outside = 0;          //!< UVs outside [0, 1]
  std::size_t shared_across_charts = 0;  //!< UV indices used by faces of two charts
  std::size_t not_discs = 0;        //!< charts whose UV triangles do not form a disc (V - E + F != 1 or loops != 1)
  std::size_t charts = 0;
  std::string first_problem;
};

//! Checks the atlas as applied to the mesh (mesh.uvs / uv_triangles) with atlas.face_chart. Overlaps are
//! tested for every pair of triangles whose UV boxes share a cell of a uniform grid (so every overlapping
//! pair is tested), by the separating axis theorem with a tolerance of 1e-7 (touching is not overlapping).
ValidityReport check_atlas(const Mesh& mesh, const Atlas& atlas);

//! Closed torus, genus 1: major radius 2, minor 0.7, n x m quads split in two.
Mesh torus(int n, int m);

}  // namespace scanpaint::atlas::test
