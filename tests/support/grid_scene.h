#pragma once
// The scene of the painter and brush settings tests: a 2 × 2 grid in the z = 0 plane, facing the default
// camera, and the two colours they paint and clear with. Core only, so any runner may use it.

#include "core/mesh.h"
#include "support/test_meshes.h"

namespace scanpaint::test {

inline constexpr Rgba8 kRed{255, 0, 0, 255};
inline constexpr Rgba8 kWhite{255, 255, 255, 255};

//! 60 × 60 cells from (-1, -1, 0) to (1, 1, 0), normals +z.
inline Mesh facing_grid() { return grid_plane(60, 60, 2.0f / 60, Vec3f(-1, -1, 0)); }

}  // namespace scanpaint::test
