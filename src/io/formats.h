#pragma once
// The per-format readers and writers behind mesh_io.h. Each reader takes the whole file's bytes and a name
// for messages; each writer appends to a ByteSink. See mesh_io.h for the shared error contract.
//
// Per-vertex data each format carries:
//   PLY  positions, normals (nx ny nz), colour (red green blue [alpha], uchar or float), and the lighting
//        coefficients as uchar vertex properties `specular` and `shininess`; `comment units <u>` for units;
//        texture coordinates as a face `texcoord` list (u v per corner; read also per vertex as
//        texture_u/texture_v, s/t or u/v), images as `comment TextureFile NAME`, face `texnumber`.
//   OBJ  positions with optional `v x y z r g b` colour (floats in [0,1]); no alpha, no coefficients;
//        texture coordinates (vt, by corner), materials (mtllib/usemtl) with map_Kd images as textures.
//   OFF  positions; COFF adds per-vertex colour (r g b [a], ints 0-255 or floats 0-1).
//   STL  positions only; vertices are welded by exact position, in order of first appearance, on reading.
//        Written binary, for monochrome printing: every triangle with its own corners and a unit facet
//        normal, the file's coordinates rounded to float.
//   3MF  (written only) positions and colour for full-colour printing: one colour group entry per vertex
//        (each triangle's p1 p2 p3 name its corners' colours, alpha kept) or, with
//        WriteOptions::print_triangle_colors, one per triangle (the mean of its corners). The model's unit
//        is the mesh's (millimetre when unknown). Triangles that repeat a vertex, which 3MF forbids and
//        which have no area, are left out.
//   VRML 2 (.wrl, written only) an IndexedFaceSet with positions, per-vertex colour (no alpha) and normals.
//   GLB  POSITION, NORMAL, COLOR_0 (normalized unsigned byte VEC4), and the coefficients as the custom
//        attribute _SCANPAINT_MATERIAL (normalized unsigned byte VEC2: specular, shininess); TEXCOORD_0 and
//        baseColorTexture images (embedded PNG when written; see glb.cpp for seams and the v direction).

#include <filesystem>
#include <span>

#include "core/mesh.h"
#include "io/byte_sink.h"
#include "io/mesh_io.h"

namespace scanpaint::io {

Mesh read_ply(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
//! `name`: the file being written, whose stem names the texture images (texture_io::texture_file_name).
void write_ply(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {},
               const std::filesystem::path& name = "mesh.ply");

Mesh read_obj(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
//! A textured mesh names STEM.mtl (mtllib) and a material per texture (usemtl texture<i>); write_mesh writes
//! the MTL and the PNG images beside the OBJ (write_obj_materials gives the MTL's text).
void write_obj(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {},
               const std::filesystem::path& name = "mesh.obj");
//! The MTL file of a textured mesh written as `name`: newmtl texture<i>, Kd 1 1 1, map_Kd of its PNG.
std::string write_obj_materials(const Mesh& mesh, const std::filesystem::path& name);
//! The name of the MTL file beside an OBJ written as `name` (STEM.mtl).
std::string obj_material_file_name(const std::filesystem::path& name);

Mesh read_off(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
//! Writes COFF when the mesh has colours, OFF otherwise.
void write_off(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

//! ASCII or binary, detected from the content (not from a leading "solid", which binary files also use).
Mesh read_stl(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});

void write_stl(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

//! Throws IoError naming `name` when no triangle has three distinct vertices.
void write_3mf(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {},
               const std::filesystem::path& name = "<memory>");
void write_vrml(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

Mesh read_glb(std::span<const char> bytes, const std::filesystem::path& name, const ReadOptions& options = {});
void write_glb(const Mesh& mesh, ByteSink& sink, const WriteOptions& options = {});

}  // namespace scanpaint::io
