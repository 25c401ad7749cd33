#pragma once
// Textured meshes built in code for the texel tests and benchmark.

#include <cstdint>

#include "core/mesh.h"

namespace scanpaint::texel::test {

//! An n × n grid of quads over [0, 1]² in x, y with a gentle height field z (two sine bumps of `bump`),
//! vertex normals, and one UV chart: vertex (i, j) at texel centre (4 + k·i, 4 + k·j) of a size × size
//! texture (row 4 + k·j from the top), so every vertex's UV is exactly a texel centre (size a power of two
//! keeps the UVs exact in float). Requires 8 + k·n <= size. White texture.
Mesh uv_grid(int n, int k, int size, float bump = 0.1f);

//! Random non-degenerate triangles scattered in UV and in space (possibly overlapping in UV), for
//! brute-force checks of coverage; one texture of width × height.
Mesh random_uv_triangles(int count, int width, int height, std::uint32_t seed);

//! A strip of two unit quads (x in [0, 2]) folded at x = 1 (the right quad turns up out of the plane), cut
//! along the fold into two UV charts that map the fold edge to texel centres of column 16 (chart A, x in
//! [0, 1] at columns 4..16) and column 40 (chart B, x in [1, 2] at columns 40..52), rows 4..16 for y in
//! [0, 1], every row of the edge a texel centre in both charts; n × n quads per unit square; a 64 × 32
//! texture. The seam vertices exist once (shared positions), their UVs twice.
Mesh seam_strip(int n);

}  // namespace scanpaint::texel::test
