#pragma once
// 1→4 midpoint subdivision, as the paper refines the bunny: every edge gets a vertex at its midpoint and
// every triangle becomes four. Original vertices keep their indices; edge vertices are appended after them.

#include "core/mesh.h"
#include "core/progress.h"
#include "core/topology.h"

namespace scanpaint {

//! One level. Colours and lighting coefficients of a new vertex are the mean of its edge's two endpoints
//! (rounded); normals, when present, are recomputed for the whole result. Texture coordinates are
//! subdivided by corner (a new UV per side of a seam, the mean of the face's two corner UVs) and the
//! children of a face keep its texture.
Mesh subdivide_midpoint(const Mesh& mesh, const Topology& topology);
//! `levels` levels (0 returns a copy). Throws ResourceLimit if the result would exceed 2^32 - 1 vertices or
//! faces.
Mesh subdivide_midpoint(const Mesh& mesh, int levels, const Progress* progress = nullptr);

}  // namespace scanpaint
