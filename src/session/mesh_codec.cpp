#include "session/mesh_codec.h"

#include <string>
#include <tuple>

#include "core/errors.h"
#include "session/memory_budget.h"

namespace scanpaint::session {

static_assert(sizeof(Vec3f) == 12 && sizeof(Triangle) == 12 && sizeof(Rgba8) == 4 && sizeof(Material) == 2 &&
              sizeof(Vec2f) == 8);

std::uint8_t present_arrays(const Mesh& mesh) {
  std::uint8_t a = mesh_arrays::positions | mesh_arrays::triangles;
  if (mesh.has_normals()) a |= mesh_arrays::normals;
  if (mesh.has_colors()) a |= mesh_arrays::colors;
  if (mesh.has_materials()) a |= mesh_arrays::materials;
  if (mesh.has_uvs() || !mesh.face_textures.empty()) a |= mesh_arrays::texcoords;
  if (mesh.has_textures()) a |= mesh_arrays::textures;
  return a;
}

void encode_mesh_arrays(const Mesh& mesh, std::uint8_t arrays, ByteWriter& out) {
  arrays &= present_arrays(mesh);
  out.put<std::uint64_t>(mesh.vertex_count());
  out.put<std::uint64_t>(mesh.face_count());
  out.put<std::uint8_t>(arrays);
  out.put<std::uint8_t>(static_cast<std::uint8_t>(mesh.units));
  if (arrays & mesh_arrays::positions) out.put_array(mesh.positions);
  if (arrays & mesh_arrays::triangles) out.put_array(mesh.triangles);
  if (arrays & mesh_arrays::normals) out.put_array(mesh.normals);
  if (arrays & mesh_arrays::colors) out.put_array(mesh.colors);
  if (arrays & mesh_arrays::materials) out.put_array(mesh.materials);
  if (arrays & mesh_arrays::texcoords) {
    out.put<std::uint64_t>(mesh.uvs.size());
    out.put_array(mesh.uvs);
    if (mesh.uv_triangles.size() != mesh.face_count())
      throw InvalidInput("mesh has texture coordinates for " + std::to_string(mesh.uv_triangles.size()) + " of " +
                         std::to_string(mesh.face_count()) + " faces");
    out.put_array(mesh.uv_triangles);
    out.put<std::uint8_t>(mesh.face_textures.empty() ? 0 : 1);
    if (!mesh.face_textures.empty()) out.put_array(mesh.face_textures);
  }
  if (arrays & mesh_arrays::textures) {
    out.put<std::uint32_t>(static_cast<std::uint32_t>(mesh.textures.size()));
    for (const Texture& t : mesh.textures) {
      out.put<std::uint32_t>(static_cast<std::uint32_t>(t.name.size()));
      out.put_bytes(t.name.data(), t.name.size());
      out.put<std::uint32_t>(static_cast<std::uint32_t>(t.width));
      out.put<std::uint32_t>(static_cast<std::uint32_t>(t.height));
      out.put_array(t.texels);
    }
  }
}

DecodedArrays decode_mesh_arrays(ByteReader& in, Mesh& mesh, bool memory_check) {
  DecodedArrays d;
  d.vertex_count = in.get<std::uint64_t>("vertex count");
  d.face_count = in.get<std::uint64_t>("face count");
  d.arrays = in.get<std::uint8_t>("array flags");
  const auto units = in.get<std::uint8_t>("units");
  if (d.arrays & ~mesh_arrays::all) in.fail("unknown array flags " + std::to_string(d.arrays));
  if (units > static_cast<std::uint8_t>(LengthUnit::in)) in.fail("unknown units code " + std::to_string(units));
  d.units = static_cast<LengthUnit>(units);
  if (d.vertex_count > 0xFFFFFFFFull || d.face_count > 0xFFFFFFFFull)
    in.fail("counts beyond 2^32 - 1 (" + std::to_string(d.vertex_count) + " vertices, " +
            std::to_string(d.face_count) + " faces)");
  // Refuse before allocating: first what the data can hold, then what memory can.
  std::uint64_t bytes_needed = 0;
  for (auto [bit, size, count] : {std::tuple{mesh_arrays::positions, 12u, d.vertex_count},
                                  std::tuple{mesh_arrays::triangles, 12u, d.face_count},
                                  std::tuple{mesh_arrays::normals, 12u, d.vertex_count},
                                  std::tuple{mesh_arrays::colors, 4u, d.vertex_count},
                                  std::tuple{mesh_arrays::materials, 2u, d.vertex_count}})
    if (d.arrays & bit) bytes_needed += size * count;
  if (bytes_needed > in.remaining())
    in.fail("mesh arrays of " + std::to_string(d.vertex_count) + " vertices and " + std::to_string(d.face_count) +
            " faces need " + std::to_string(bytes_needed) + " bytes, " + std::to_string(in.remaining()) + " left");
  if (memory_check) check_mesh_fits(d.vertex_count, d.face_count, in.name().string());

  Mesh fresh;
  if (d.arrays & mesh_arrays::positions) in.get_array(d.vertex_count, fresh.positions, "positions");
  if (d.arrays & mesh_arrays::triangles) in.get_array(d.face_count, fresh.triangles, "triangles");
  if (d.arrays & mesh_arrays::normals) in.get_array(d.vertex_count, fresh.normals, "normals");
  if (d.arrays & mesh_arrays::colors) in.get_array(d.vertex_count, fresh.colors, "colours");
  if (d.arrays & mesh_arrays::materials) in.get_array(d.vertex_count, fresh.materials, "materials");
  if (d.arrays & mesh_arrays::texcoords) {
    const auto uv_count = in.get<std::uint64_t>("texture coordinate count");
    if (uv_count > in.remaining() / 8) in.fail("texture coordinate count " + std::to_string(uv_count) + " exceeds the data");
    in.get_array(uv_count, fresh.uvs, "texture coordinates");
    if (d.face_count > in.remaining() / 12) in.fail("texture coordinate faces exceed the data");
    in.get_array(d.face_count, fresh.uv_triangles, "texture coordinate faces");
    const auto with_textures = in.get<std::uint8_t>("face textures flag");
    if (with_textures > 1) in.fail("face textures flag " + std::to_string(with_textures) + " is not 0 or 1");
    if (with_textures == 1) {
      if (d.face_count > in.remaining() / 2) in.fail("face textures exceed the data");
      in.get_array(d.face_count, fresh.face_textures, "face textures");
    }
  }
  if (d.arrays & mesh_arrays::textures) {
    const auto count = in.get<std::uint32_t>("texture count");
    if (count > in.remaining() / 12) in.fail("texture count " + std::to_string(count) + " exceeds the data");
    for (std::uint32_t i = 0; i < count; ++i) {
      Texture t;
      const auto name_bytes = in.get<std::uint32_t>("texture name length");
      const std::span<const char> name = in.get_bytes(name_bytes, "texture name");
      t.name.assign(name.begin(), name.end());
      const auto width = in.get<std::uint32_t>("texture width");
      const auto height = in.get<std::uint32_t>("texture height");
      if (width == 0 || height == 0 || width > 1u << 20 || height > 1u << 20 ||
          std::uint64_t{width} * height > in.remaining() / 4)
        in.fail("texture " + std::to_string(i) + " of " + std::to_string(width) + " x " + std::to_string(height) +
                " texels is empty or exceeds the data");
      t.width = static_cast<int>(width);
      t.height = static_cast<int>(height);
      in.get_array(std::uint64_t{width} * height, t.texels, "texels");
      fresh.textures.push_back(std::move(t));
    }
  }
  if (d.arrays & mesh_arrays::texcoords) {
    mesh.uvs.swap(fresh.uvs);
    mesh.uv_triangles.swap(fresh.uv_triangles);
    mesh.face_textures.swap(fresh.face_textures);
  }
  if (d.arrays & mesh_arrays::textures) mesh.textures.swap(fresh.textures);
  if (d.arrays & mesh_arrays::positions) mesh.positions.swap(fresh.positions);
  if (d.arrays & mesh_arrays::triangles) mesh.triangles.swap(fresh.triangles);
  if (d.arrays & mesh_arrays::normals) mesh.normals.swap(fresh.normals);
  if (d.arrays & mesh_arrays::colors) mesh.colors.swap(fresh.colors);
  if (d.arrays & mesh_arrays::materials) mesh.materials.swap(fresh.materials);
  mesh.units = d.units;
  return d;
}

}  // namespace scanpaint::session
