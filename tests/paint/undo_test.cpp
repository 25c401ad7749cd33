#include "paint/undo.h"

#include <gtest/gtest.h>

#include <cstring>

#include "core/errors.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

Mesh coloured_tetrahedron() {
  Mesh m = scanpaint::test::tetrahedron();
  compute_vertex_normals(m);
  scanpaint::test::randomize_colors(m, 1);
  m.ensure_materials();
  return m;
}

TEST(MeshDelta, SwapUndoesAndRedoes) {
  Mesh mesh = coloured_tetrahedron();
  const Mesh before = mesh;
  MeshDelta delta = MeshDelta::for_mesh(mesh);
  // Record previous values, then change the mesh (as a stroke does).
  delta.color_vertices = {2, 0};
  delta.colors = {mesh.colors[2], mesh.colors[0]};
  delta.material_vertices = {3};
  delta.materials = {mesh.materials[3]};
  delta.geometry_vertices = {1};
  delta.positions = {mesh.positions[1]};
  delta.normals = {mesh.normals[1]};
  delta.triangle_faces = {0};
  delta.triangles = {mesh.triangles[0]};
  mesh.colors[2] = {1, 2, 3, 4};
  mesh.colors[0] = {5, 6, 7, 8};
  mesh.materials[3] = {9, 10};
  mesh.positions[1] = {7, 7, 7};
  mesh.normals[1] = {0, 1, 0};
  mesh.triangles[0] = {0, 2, 1};
  const Mesh after = mesh;
  EXPECT_FALSE(delta.is_noop(mesh));

  swap_delta(mesh, delta);
  EXPECT_EQ(mesh.colors, before.colors);
  EXPECT_EQ(mesh.materials, before.materials);
  EXPECT_EQ(mesh.positions, before.positions);
  EXPECT_EQ(mesh.normals, before.normals);
  EXPECT_EQ(mesh.triangles, before.triangles);
  swap_delta(mesh, delta);
  EXPECT_EQ(mesh.colors, after.colors);
  EXPECT_EQ(mesh.materials, after.materials);
  EXPECT_EQ(mesh.positions, after.positions);
  EXPECT_EQ(mesh.triangles, after.triangles);
}

TEST(MeshDelta, AppendedGeometryIsTruncatedAndRestored) {
  Mesh mesh = coloured_tetrahedron();
  const Mesh before = mesh;
  MeshDelta delta = MeshDelta::for_mesh(mesh);
  mesh.positions.push_back({3, 3, 3});
  mesh.normals.push_back({0, 0, 1});
  mesh.colors.push_back({1, 1, 1, 1});
  mesh.materials.push_back({2, 2});
  mesh.triangles.push_back({0, 1, 4});
  const Mesh after = mesh;
  EXPECT_TRUE(delta.changes_counts(mesh));
  swap_delta(mesh, delta);
  EXPECT_EQ(mesh.positions, before.positions);
  EXPECT_EQ(mesh.normals, before.normals);
  EXPECT_EQ(mesh.colors, before.colors);
  EXPECT_EQ(mesh.materials, before.materials);
  EXPECT_EQ(mesh.triangles, before.triangles);
  EXPECT_EQ(delta.tail.positions.size(), 1u);
  EXPECT_GT(delta.memory_bytes(), sizeof(MeshDelta));
  swap_delta(mesh, delta);
  EXPECT_EQ(mesh.positions, after.positions);
  EXPECT_EQ(mesh.colors, after.colors);
  EXPECT_EQ(mesh.materials, after.materials);
  EXPECT_EQ(mesh.triangles, after.triangles);
  EXPECT_TRUE(delta.tail.positions.empty());
}

// What an edge split does to a textured tetrahedron (by hand): face 0 rewritten with a new corner UV, one face,
// one vertex and one UV appended, the new face's texture index; the delta takes all of it back and forth.
TEST(MeshDelta, TextureCoordinatesOfSplitFacesAreRestoredBitForBit) {
  Mesh mesh = coloured_tetrahedron();
  mesh.uvs = {{0, 0}, {1, 0}, {0, 1}, {1, 1}, {0.5f, -0.0f}};
  mesh.uv_triangles = {{0, 1, 2}, {0, 3, 1}, {1, 3, 2}, {0, 2, 4}};
  mesh.textures = {Texture{"a", 1, 1, {Rgba8{}}}, Texture{"b", 1, 1, {Rgba8{}}}};
  mesh.face_textures = {0, 1, 1, 0};
  mesh.validate();
  const Mesh before = mesh;
  MeshDelta delta = MeshDelta::for_mesh(mesh);
  delta.triangle_faces = {0};
  delta.triangles = {mesh.triangles[0]};
  delta.uv_triangles = {mesh.uv_triangles[0]};
  const Triangle t = mesh.triangles[0];
  mesh.positions.push_back(0.5f * (mesh.positions[t[0]] + mesh.positions[t[1]]));
  mesh.normals.push_back({0, 0, 1});
  mesh.colors.push_back({9, 9, 9, 9});
  mesh.materials.push_back({1, 1});
  mesh.triangles[0] = {t[0], 4, t[2]};
  mesh.triangles.push_back({4, t[1], t[2]});
  mesh.uvs.push_back({0.5f, 0.1f});
  mesh.uv_triangles[0] = {0, 5, 2};
  mesh.uv_triangles.push_back({5, 1, 2});
  mesh.face_textures.push_back(0);
  mesh.validate();
  const Mesh after = mesh;
  EXPECT_TRUE(delta.changes_counts(mesh));
  swap_delta(mesh, delta);
  EXPECT_NO_THROW(mesh.validate());
  EXPECT_EQ(std::memcmp(mesh.uvs.data(), before.uvs.data(), before.uvs.size() * sizeof(Vec2f)), 0);
  EXPECT_EQ(mesh.uvs.size(), before.uvs.size());
  EXPECT_EQ(mesh.uv_triangles, before.uv_triangles);
  EXPECT_EQ(mesh.face_textures, before.face_textures);
  EXPECT_EQ(mesh.triangles, before.triangles);
  EXPECT_EQ(delta.tail.uvs.size(), 1u);
  EXPECT_EQ(delta.tail.uv_triangles.size(), 1u);
  EXPECT_EQ(delta.tail.face_textures.size(), 1u);
  swap_delta(mesh, delta);
  EXPECT_EQ(mesh.uvs, after.uvs);
  EXPECT_EQ(mesh.uv_triangles, after.uv_triangles);
  EXPECT_EQ(mesh.face_textures, after.face_textures);
  EXPECT_TRUE(delta.tail.uvs.empty());

  // Refused, the mesh untouched: a restored face naming a UV that will not exist, an appended face without
  // its texture coordinates.
  swap_delta(mesh, delta);  // back to `before`; delta now appends
  MeshDelta dangling = MeshDelta::for_mesh(mesh);
  dangling.triangle_faces = {1};
  dangling.triangles = {mesh.triangles[1]};
  dangling.uv_triangles = {{0, 3, 5}};
  EXPECT_THROW(swap_delta(mesh, dangling), InvalidInput);
  MeshDelta no_uvs = delta;
  no_uvs.tail.uv_triangles.clear();
  EXPECT_THROW(swap_delta(mesh, no_uvs), InvalidInput);
  EXPECT_EQ(mesh.uv_triangles, before.uv_triangles);
  EXPECT_EQ(mesh.triangles, before.triangles);
  EXPECT_EQ(mesh.uvs.size(), before.uvs.size());
}

TEST(MeshDelta, BadDeltasAreRefusedWithoutTouchingTheMesh) {
  Mesh mesh = coloured_tetrahedron();
  const Mesh before = mesh;
  MeshDelta out_of_range = MeshDelta::for_mesh(mesh);
  out_of_range.color_vertices = {0, 4};
  out_of_range.colors = {{0, 0, 0, 0}, {0, 0, 0, 0}};
  EXPECT_THROW(swap_delta(mesh, out_of_range), InvalidInput);
  EXPECT_EQ(mesh.colors, before.colors);  // the first, valid entry was not applied either

  MeshDelta mismatched = MeshDelta::for_mesh(mesh);
  mismatched.material_vertices = {1};
  EXPECT_THROW(swap_delta(mesh, mismatched), InvalidInput);

  MeshDelta missing_tail = MeshDelta::for_mesh(mesh);
  missing_tail.vertex_count = mesh.vertex_count() + 2;
  EXPECT_THROW(swap_delta(mesh, missing_tail), InvalidInput);

  MeshDelta dangling = MeshDelta::for_mesh(mesh);
  dangling.vertex_count = 3;  // would cut vertex 3, which the triangles still use... through a restored one
  dangling.triangle_faces = {0};
  dangling.triangles = {{0, 1, 3}};
  EXPECT_THROW(swap_delta(mesh, dangling), InvalidInput);
  EXPECT_EQ(mesh.positions, before.positions);
  EXPECT_EQ(mesh.triangles, before.triangles);
}

MeshDelta colour_step(const Mesh& mesh, std::uint32_t v, std::size_t padding) {
  MeshDelta d = MeshDelta::for_mesh(mesh);
  d.color_vertices.assign(padding, v);  // a large step (entries repeat one vertex: fine for the budget test)
  d.colors.assign(padding, mesh.colors[v]);
  return d;
}

TEST(UndoHistory, DropsTheOldestStepsBeyondTheBudget) {
  const Mesh mesh = coloured_tetrahedron();
  const std::size_t step = colour_step(mesh, 0, 100).memory_bytes();
  UndoHistory history(3 * step);
  for (int i = 0; i < 5; ++i) history.push(colour_step(mesh, 0, 100));
  EXPECT_EQ(history.undo_depth(), 3u);
  EXPECT_EQ(history.dropped(), 2u);
  EXPECT_LE(history.memory_bytes(), history.budget_bytes());

  UndoHistory tiny(step / 2);
  tiny.push(colour_step(mesh, 0, 100));
  EXPECT_FALSE(tiny.can_undo());  // a step over the whole budget is not kept
  EXPECT_EQ(tiny.memory_bytes(), 0u);
}

TEST(UndoHistory, UndoRedoAndANewStepClearsRedo) {
  Mesh mesh = coloured_tetrahedron();
  const auto original = mesh.colors;
  UndoHistory history(1 << 20);
  MeshDelta d = MeshDelta::for_mesh(mesh);
  d.color_vertices = {1};
  d.colors = {mesh.colors[1]};
  mesh.colors[1] = {0, 0, 0, 0};
  const auto painted = mesh.colors;
  history.push(std::move(d));
  EXPECT_EQ(history.redo(mesh), nullptr);
  ASSERT_NE(history.undo(mesh), nullptr);
  EXPECT_EQ(mesh.colors, original);
  EXPECT_EQ(history.undo(mesh), nullptr);
  ASSERT_NE(history.redo(mesh), nullptr);
  EXPECT_EQ(mesh.colors, painted);
  history.undo(mesh);
  history.push(MeshDelta::for_mesh(mesh));
  EXPECT_FALSE(history.can_redo());
  EXPECT_EQ(history.undo_depth(), 1u);
}

}  // namespace
}  // namespace scanpaint::paint
