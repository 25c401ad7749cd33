// Other programs read scanpaint's textured GLB and OBJ + MTL + PNG back with the texture where the UVs say:
// Open3D (python3-open3d) always when it imports, Blender where installed. Each skips with a message when
// the program is missing.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "io/mesh_io.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "support/textured_meshes.h"

namespace scanpaint::io {
namespace {

// Debian's python3 (where python3-open3d installs), not whichever python3 comes first on PATH.
std::string python() { return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3"; }

bool open3d_available() {
  static const bool available = test::run({python(), "-c", "import open3d"}).exit_code == 0;
  return available;
}

// The texel of face f's UV centroid in scanpaint's convention (v up, row 0 at the top).
Rgba8 centroid_texel(const Mesh& m, std::size_t f, Vec2f* centroid = nullptr) {
  Vec2f c = Vec2f::Zero();
  for (std::size_t k = 0; k < 3; ++k) c += test::corner_uv(m, f, k) / 3.0f;
  if (centroid) *centroid = c;
  const Texture& t = m.textures[m.face_texture(f)];
  const int x = std::min(static_cast<int>(c.x() * static_cast<float>(t.width)), t.width - 1);
  const int y = std::min(static_cast<int>((1.0f - c.y()) * static_cast<float>(t.height)), t.height - 1);
  return t.texels[static_cast<std::size_t>(y) * static_cast<std::size_t>(t.width) + static_cast<std::size_t>(x)];
}

void expect_open3d_sees_the_texture(const std::filesystem::path& file, const Mesh& mesh, bool all_textures) {
  const auto r = test::run({python(), SCANPAINT_OPEN3D_SCRIPT, file.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  ASSERT_EQ(j["triangles"], mesh.face_count());
  ASSERT_EQ(j["corner_uvs"], 3 * mesh.face_count());
  // The images it found (Open3D may add an empty one for a default material, left out here); which face uses
  // which is checked by the texels below, since the two textures differ everywhere.
  ASSERT_GE(j["textures"].size(), 1u);
  if (all_textures) {
    ASSERT_EQ(j["textures"].size(), mesh.textures.size());
  }
  std::size_t checked = 0;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const auto& face = j["faces"][f];
    if (!face.contains("texel")) continue;
    if (!all_textures && mesh.face_texture(f) != 0) continue;
    Vec2f ours;
    const Rgba8 expected = centroid_texel(mesh, f, &ours);
    const double u = face["u"], v = face["v"];
    ASSERT_NEAR(u, ours.x(), 1e-5) << "face " << f;
    // Open3D keeps OBJ's v and gives glTF's as 1 - v (flipping the images it loads so that their first row
    // is v = 0): the texel it has at the face's UV centroid must be the one scanpaint put there.
    const bool same_v = std::abs(v - ours.y()) < 1e-5;
    ASSERT_TRUE(same_v || std::abs(v - (1.0 - ours.y())) < 1e-5) << "face " << f << " v " << v;
    const auto& texel = face["texel"];
    ASSERT_GE(texel.size(), 3u);
    EXPECT_EQ(texel[0], expected.r) << "face " << f;
    EXPECT_EQ(texel[1], expected.g) << "face " << f;
    EXPECT_EQ(texel[2], expected.b) << "face " << f;
    ++checked;
  }
  EXPECT_GE(checked, 6u);
}

TEST(TextureInterop, Open3dReadsTheObjMtlAndPng) {
  if (!open3d_available()) GTEST_SKIP() << "python3 cannot import open3d (Debian: python3-open3d)";
  test::TempDir dir;
  const Mesh cube = test::textured_cube();
  write_mesh(cube, dir / "cube.obj");
  expect_open3d_sees_the_texture(dir / "cube.obj", cube, true);
}

TEST(TextureInterop, Open3dReadsTheGlb) {
  if (!open3d_available()) GTEST_SKIP() << "python3 cannot import open3d (Debian: python3-open3d)";
  test::TempDir dir;
  // One texture: Open3D 0.16's glTF reader keeps the first material's base colour texture only.
  const Mesh cube = test::textured_cube(false);
  write_mesh(cube, dir / "cube.glb");
  expect_open3d_sees_the_texture(dir / "cube.glb", cube, false);
}

TEST(TextureInterop, BlenderImportsTheGlbAndObj) {
  if (test::run({"sh", "-c", "command -v blender"}).exit_code != 0) GTEST_SKIP() << "blender is not installed";
  test::TempDir dir;
  write_mesh(test::textured_cube(), dir / "cube.glb");
  write_mesh(test::textured_cube(), dir / "cube.obj");
  const std::string script =
      "import bpy, sys\n"
      "bpy.ops.wm.read_factory_settings(use_empty=True)\n"
      "try:\n"
      "    bpy.ops.import_scene.gltf(filepath=sys.argv[-2])\n"
      "except Exception as e:\n"
      "    print('GLTF_IMPORT_FAILED', e)\n"
      "    sys.exit(3)\n"
      "bpy.ops.import_scene.obj(filepath=sys.argv[-1])\n"
      "images = [i for i in bpy.data.images if i.size[0] > 0]\n"
      "uv = [o for o in bpy.data.objects if o.type == 'MESH' and o.data.uv_layers]\n"
      "print('RESULT', len(images), len(uv))\n";
  const auto r = test::run({"blender", "--background", "--factory-startup", "--python-expr", script, "--",
                            (dir / "cube.glb").string(), (dir / "cube.obj").string()});
  if (r.out.find("GLTF_IMPORT_FAILED") != std::string::npos && r.out.find("numpy") != std::string::npos)
    GTEST_SKIP() << "Blender's glTF importer fails on this system (Debian 12's numpy.bool packaging issue)";
  ASSERT_NE(r.out.find("RESULT"), std::string::npos) << r.out << r.err;
  const std::string result = r.out.substr(r.out.find("RESULT"));
  int images = 0, meshes = 0;
  ASSERT_EQ(std::sscanf(result.c_str(), "RESULT %d %d", &images, &meshes), 2);
  EXPECT_GE(images, 2);  // the GLB's embedded and the OBJ's PNGs
  EXPECT_GE(meshes, 2);
}

}  // namespace
}  // namespace scanpaint::io
