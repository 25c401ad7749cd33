// Texture coordinates and textures through the project file and the journal, bit for bit.

#include <gtest/gtest.h>

#include "core/subdivide.h"
#include "io/mesh_io.h"
#include "session/hash.h"
#include "session/journal.h"
#include "session/project.h"
#include "session_test_support.h"
#include "support/temp_dir.h"
#include "support/textured_meshes.h"

namespace scanpaint::session {
namespace {

using test::identical;

TEST(TexturedSession, ProjectKeepsUvsSeamsAndTexturesBitForBit) {
  Project p;
  p.id = 42;
  p.mesh = scanpaint::test::textured_cube();
  p.mesh.uvs[5].x() = -0.0f;  // a signed zero is kept as such
  p.mesh.ensure_colors({10, 20, 30, 255});
  const std::string bytes = encode_project(p);
  const Project q = decode_project(bytes, "cube.scanpaint");
  EXPECT_TRUE(identical(q.mesh, p.mesh));
  EXPECT_EQ(encode_project(q), bytes);
  EXPECT_EQ(mesh_hash(q.mesh), mesh_hash(p.mesh));
  // The hash sees the texels: a changed texel is another mesh.
  Mesh other = p.mesh;
  other.textures[1].texels[3].g ^= 1;
  EXPECT_NE(mesh_hash(other), mesh_hash(p.mesh));
  // Every truncation of the textured MESH chunk is a clean error.
  for (std::size_t cut = bytes.size() - 1; cut > bytes.size() - 400; cut -= 7)
    EXPECT_THROW(decode_project(bytes.substr(0, cut), "cut.scanpaint"), IoError) << cut;
}

TEST(TexturedSession, NewProjectReadsTheImagesBesideTheMesh) {
  scanpaint::test::TempDir dir;
  const Mesh cube = scanpaint::test::textured_cube();
  io::write_mesh(cube, dir / "cube.obj");
  const Project p = new_project(dir / "cube.obj");
  ASSERT_EQ(p.mesh.textures.size(), 2u);
  EXPECT_TRUE(p.mesh.textures[1].texels == cube.textures[1].texels);
}

// A topology change on a textured mesh (here a whole subdivision) and paint after it replay to the same
// mesh, texture coordinates and textures included.
TEST(TexturedSession, JournalReplaysTopologyChangesOfATexturedMesh) {
  scanpaint::test::TempDir dir;
  Mesh mesh = scanpaint::test::textured_cube();
  mesh.ensure_colors({1, 2, 3, 4});
  const Mesh base = mesh;
  {
    JournalWriter journal(dir / "j", JournalBase::of(1, base), test::unsynced_journal_options());
    journal.sync_arrays(mesh);
    mesh = subdivide_midpoint(mesh, 1);
    paint::ChangeSet changes;
    changes.topology = true;
    journal.append(mesh, changes);
    paint::ChangeSet colour;
    colour.vertices = {9, 0};
    mesh.colors[9] = {7, 7, 7, 7};
    mesh.colors[0] = {8, 8, 8, 8};
    journal.append(mesh, colour);
  }
  Mesh replayed = base;
  const JournalReplay replay = replay_journal(test::read_bytes(dir / "j"), "j", replayed);
  EXPECT_TRUE(replay.clean()) << replay.problem;
  EXPECT_TRUE(identical(replayed, mesh));
  EXPECT_EQ(replayed.uv_triangles.size(), 48u);
}

}  // namespace
}  // namespace scanpaint::session
