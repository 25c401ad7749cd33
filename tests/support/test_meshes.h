#pragma once
// Meshes built in code for tests, and the paths of the real meshes some tests read.

#include <filesystem>
#include <optional>
#include <random>

#include "core/mesh.h"

namespace scanpaint::test {

//! Regular tetrahedron, outward-facing, closed: 4 vertices, 4 faces, 6 edges, no boundary.
Mesh tetrahedron();
//! A cone of n side triangles around an apex, with an open base: n + 1 vertices, n faces, n boundary edges.
Mesh open_cone(int n = 8, float radius = 1.0f, float height = 1.0f);
//! Two disjoint tetrahedra (the second offset by +3 in x).
Mesh two_components();
//! Two triangles sharing only vertex 0 (a bowtie: non-manifold vertex, manifold edges), plus a fan of three
//! triangles on one edge (a non-manifold edge).
Mesh bowtie_and_fan();
//! A flat grid in the z = 0 plane with (nx+1)*(ny+1) vertices, spacing h, facing +z, lower-left corner at
//! origin.
Mesh grid_plane(int nx, int ny, float h = 1.0f, Vec3f origin = Vec3f::Zero());
//! Unit-radius icosphere: levels of 1→4 subdivision projected to the sphere (levels 0: 12 vertices).
Mesh icosphere(int levels);
//! A closed cylinder about +Z (radius 1, z in [-1.5, 1.5], 64 segments, 16 rings, capped by fans): every
//! turn about its axis maps it onto itself, the symmetric object automatic alignment must not guess on.
Mesh closed_cylinder();
//! Random colours for every vertex.
void randomize_colors(Mesh& mesh, std::uint32_t seed);

//! /usr/share/glmark2/models/bunny.obj (package glmark2-data, installed by scripts/install-deps.sh). Throws
//! std::runtime_error naming the package when the file is missing, so that the test fails saying why.
std::filesystem::path glmark2_bunny_path();
//! ../shared/data/stanford-bunny.obj when present (bun_zipper); tests must not require it.
std::optional<std::filesystem::path> stanford_bunny_path();

}  // namespace scanpaint::test
