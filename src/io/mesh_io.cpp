#include "io/mesh_io.h"

#include <algorithm>
#include <array>
#include <memory>
#include <bit>
#include <cctype>
#include <string>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "core/errors.h"
#include "core/memory_budget.h"
#include "io/formats.h"
#include "io/mapped_file.h"
#include "io/texture_files.h"

namespace scanpaint::io {

MeshFormat format_from_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".ply") return MeshFormat::ply;
  if (ext == ".obj") return MeshFormat::obj;
  if (ext == ".off") return MeshFormat::off;
  if (ext == ".stl") return MeshFormat::stl;
  if (ext == ".glb") return MeshFormat::glb;
  if (ext == ".3mf") return MeshFormat::threemf;
  if (ext == ".wrl") return MeshFormat::vrml;
  throw IoError(path, "unknown mesh format '" + ext + "' (expected .ply, .obj, .off, .stl, .glb, .3mf or .wrl)");
}

std::string_view to_string(MeshFormat format) {
  switch (format) {
    case MeshFormat::ply: return "ply";
    case MeshFormat::obj: return "obj";
    case MeshFormat::off: return "off";
    case MeshFormat::stl: return "stl";
    case MeshFormat::glb: return "glb";
    case MeshFormat::threemf: return "3mf";
    case MeshFormat::vrml: return "vrml";
  }
  return "unknown";
}

bool is_readable(MeshFormat format) { return format != MeshFormat::threemf && format != MeshFormat::vrml; }

namespace {

Mesh read_by_format(std::span<const char> bytes, MeshFormat format, const std::filesystem::path& name,
                    const ReadOptions& options) {
  switch (format) {
    case MeshFormat::ply: return read_ply(bytes, name, options);
    case MeshFormat::obj: return read_obj(bytes, name, options);
    case MeshFormat::off: return read_off(bytes, name, options);
    case MeshFormat::stl: return read_stl(bytes, name, options);
    case MeshFormat::glb: return read_glb(bytes, name, options);
    case MeshFormat::threemf:
    case MeshFormat::vrml:
      throw IoError(name, "scanpaint writes " + std::string(to_string(format)) + " files for printing but does not read them");
  }
  throw IoError(name, "unknown mesh format");
}

// The position's bits, with -0 made +0 so that equal positions give equal keys.
struct PositionKey {
  std::array<std::uint32_t, 3> bits;
  friend bool operator==(const PositionKey&, const PositionKey&) = default;
};

struct PositionKeyHash {
  std::size_t operator()(const PositionKey& key) const {
    std::uint64_t h = key.bits[0];
    h = h * 0x9E3779B97F4A7C15ull ^ key.bits[1];
    h = h * 0xC2B2AE3D27D4EB4Full ^ key.bits[2];
    h *= 0x165667B19E3779F9ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

}  // namespace

std::size_t weld_by_position(Mesh& mesh) {
  const std::size_t n = mesh.vertex_count();
  std::unordered_map<PositionKey, std::uint32_t, PositionKeyHash> first_index;
  first_index.reserve(n);
  std::vector<std::uint32_t> remap(n);
  // Exact source coordinates are compacted with the rest when there is one per vertex; otherwise dropped
  // (writers then use the shifted floats, which have float precision near the local origin).
  if (mesh.source_positions.size() != n) mesh.source_positions.clear();
  const bool exact = !mesh.source_positions.empty();
  std::uint32_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f& p = mesh.positions[i];
    const PositionKey key{{std::bit_cast<std::uint32_t>(p.x() + 0.0f), std::bit_cast<std::uint32_t>(p.y() + 0.0f),
                           std::bit_cast<std::uint32_t>(p.z() + 0.0f)}};
    const auto [it, inserted] = first_index.try_emplace(key, kept);
    if (inserted) {
      // Compacting in place is safe: kept <= i, so the slot written was already read.
      mesh.positions[kept] = p;
      if (mesh.has_normals()) mesh.normals[kept] = mesh.normals[i];
      if (mesh.has_colors()) mesh.colors[kept] = mesh.colors[i];
      if (mesh.has_materials()) mesh.materials[kept] = mesh.materials[i];
      if (exact) mesh.source_positions[kept] = mesh.source_positions[i];
      ++kept;
    }
    remap[i] = it->second;
  }
  for (Triangle& t : mesh.triangles) {
    for (std::uint32_t& index : t) index = remap[index];
  }
  mesh.positions.resize(kept);
  if (mesh.has_normals()) mesh.normals.resize(kept);
  if (mesh.has_colors()) mesh.colors.resize(kept);
  if (mesh.has_materials()) mesh.materials.resize(kept);
  if (exact) mesh.source_positions.resize(kept);
  return n - kept;
}

Mesh read_mesh_from_memory(std::span<const char> bytes, MeshFormat format, const std::filesystem::path& name,
                           const ReadOptions& options) {
  if (bytes.empty()) throw IoError(name, "file is empty", FileLocation{std::nullopt, 0});
  Mesh mesh = read_by_format(bytes, format, name, options);
  if (options.weld) weld_by_position(mesh);
  return mesh;
}

Mesh read_mesh(const std::filesystem::path& path, const ReadOptions& options) {
  const MeshFormat format = format_from_extension(path);
  if (options.check_memory) {
    // The file's bytes stay in memory while the arrays are filled. Binary data expands at most about 1:1
    // into the arrays; text (PLY may be ASCII) at most 1.5:1 (an 8-byte line "v 0 0 0" becomes a 12-byte
    // position).
    std::error_code error;
    const std::uintmax_t size = std::filesystem::file_size(path, error);
    if (!error) {
      const bool text = format == MeshFormat::obj || format == MeshFormat::off || format == MeshFormat::ply;
      const double factor = text ? 2.5 : 2.0;
      const double estimate = std::min(static_cast<double>(size) * factor, 1.8e19);
      check_bytes_fit(static_cast<std::uint64_t>(estimate), path.string(), "reading this " +
                      std::to_string(size) + "-byte file", options.available_memory_bytes);
    }
  }
  const MappedFile file(path);
  if (options.external_files) return read_mesh_from_memory(file.bytes(), format, path, options);
  ReadOptions beside = options;
  beside.external_files = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  return read_mesh_from_memory(file.bytes(), format, path, beside);
}

void write_mesh_to_sink(const Mesh& mesh, MeshFormat format, ByteSink& sink, const WriteOptions& options,
                        const std::filesystem::path& name) {
  try {
    mesh.validate();
  } catch (const InvalidInput& e) {
    throw IoError(name, std::string("refusing to write an invalid mesh: ") + e.what());
  }
  switch (format) {
    case MeshFormat::ply: write_ply(mesh, sink, options, name); return;
    case MeshFormat::obj: write_obj(mesh, sink, options, name); return;
    case MeshFormat::off: write_off(mesh, sink, options); return;
    case MeshFormat::glb: write_glb(mesh, sink, options); return;
    case MeshFormat::stl: write_stl(mesh, sink, options); return;
    case MeshFormat::threemf: write_3mf(mesh, sink, options, name); return;
    case MeshFormat::vrml: write_vrml(mesh, sink, options); return;
  }
}

void write_mesh(const Mesh& mesh, const std::filesystem::path& path, const WriteOptions& options) {
  const MeshFormat format = format_from_extension(path);
  AtomicFile file(path);
  write_mesh_to_sink(mesh, format, file, options, path);
  // OBJ and PLY name their textures' images (and OBJ its MTL) beside the mesh: all are written to
  // temporaries first and renamed into place only once every one is complete, the mesh last.
  std::vector<std::unique_ptr<AtomicFile>> companions;
  if ((format == MeshFormat::obj || format == MeshFormat::ply) && mesh.has_uvs() && mesh.has_textures()) {
    const std::filesystem::path folder = path.parent_path();
    for (std::size_t t = 0; t < mesh.textures.size(); ++t) {
      const std::vector<char> png = texture_io::encode_png(mesh.textures[t]);
      companions.push_back(std::make_unique<AtomicFile>(
          folder / texture_io::texture_file_name(path, t, mesh.textures.size())));
      companions.back()->write(png.data(), png.size());
    }
    if (format == MeshFormat::obj) {
      companions.push_back(std::make_unique<AtomicFile>(folder / obj_material_file_name(path)));
      companions.back()->write(write_obj_materials(mesh, path));
    }
  }
  for (const auto& companion : companions) companion->commit();
  file.commit();
}

}  // namespace scanpaint::io
