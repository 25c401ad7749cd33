#pragma once
// The per-format readers and writers behind mesh_io.h. Each reader takes the whole file's bytes and a name
// for messages; each writer appends to a ByteSink. See mesh_io.h for the shared error contract.
//
// Per-vertex data each format carries:
//   PLY  positions, normals (nx ny nz), colour (red green blue [alpha], uchar or float), and the lighting
//        coefficients as uchar vertex properties `specular` and `shininess`; `comment units <u>` for units.
//   OBJ  positions with optional `v x y z r g b` colour (floats in [0,1]); no alpha, no coefficients.
//   OFF  positions; COFF adds per-vertex colour (r g b [a], ints 0-255 or floats 0-1).
//   STL  positions only (read only); vertices are welded by exact position, in order of first appearance.
//   GLB  POSITION, NORMAL, COLOR_0 (normalized unsigned byte VEC4), and the coefficients as the custom
//        attribute _SCANPAINT_MATERIAL (normalized unsigned byte VEC2: specular, shininess).

#include <filesystem>
#include <span>

#include "core/mesh.h"
#include "io/byte_sink.h"
#include "io/mesh_io.h"

namespace scanpaint {

Mesh read_ply(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
void write_ply(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

Mesh read_obj(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
void write_obj(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

Mesh read_off(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
//! Writes COFF when the mesh has colours, OFF otherwise.
void write_off(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

//! ASCII or binary, detected from the content (not from a leading "solid", which binary files also use).
Mesh read_stl(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});

Mesh read_glb(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
void write_glb(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

}  // namespace scanpaint
