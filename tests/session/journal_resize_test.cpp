// Displacement changes the vertex and face counts: the journal records such samples as resize records
// (the touched and appended vertices and faces only), not as copies of the whole mesh, and recovery after
// an unsaved session gives exactly the mesh that was on screen, through strokes, undo and redo.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "io/mesh_io.h"
#include "session/session.h"
#include "session_test_support.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "support/textured_meshes.h"

namespace scanpaint::session {
namespace {

using test::identical;

paint::Brush pulling_brush() {
  paint::Brush brush;
  brush.shape.radius = 0.3f;
  brush.filter.kind = paint::FilterKind::distance;
  brush.displace = paint::Displacement{0.08f, 1, 0.1f};
  return brush;
}

paint::Brush colour_brush() {
  paint::Brush brush;
  brush.shape.radius = 0.25f;
  brush.source = std::make_shared<paint::SolidColor>(Rgba8{20, 200, 40, 255});
  return brush;
}

paint::BrushPose pose_on_sphere(double t) {
  const Vec3f p(static_cast<float>(std::cos(t)), static_cast<float>(std::sin(t)), 0.2f);
  const Vec3f n = p.normalized();
  return paint::BrushPose::pointing(1.02f * n, -n);
}

std::uintmax_t full_snapshot_bytes(const Mesh& m) {
  return m.vertex_count() * (2 * sizeof(Vec3f) + sizeof(Rgba8)) + m.face_count() * sizeof(Triangle);
}

TEST(JournalResize, DisplacementIsJournaledCompactlyAndRecoveredBitForBit) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(4), dir / "ball.ply");
  Session::create(dir / "ball.ply", dir / "ball.scanpaint", test::fast_session_options());
  const auto project = dir / "ball.scanpaint";

  Mesh on_screen;
  std::size_t samples = 0;
  std::uintmax_t snapshot_bytes = 0;
  {
    Session session(project, test::fast_session_options());
    const std::size_t vertices_before = session.mesh().vertex_count();
    session.set_brush(pulling_brush());
    for (int i = 0; i < 12; ++i, ++samples) session.paint(pose_on_sphere(0.01 * i));
    session.end_stroke();
    for (int i = 0; i < 10; ++i, ++samples) session.paint(pose_on_sphere(1.5 + 0.01 * i));
    session.end_stroke();
    ASSERT_GT(session.mesh().vertex_count(), vertices_before) << "the pulls must split edges";
    const std::size_t after_two = session.mesh().vertex_count();
    session.undo();  // the second stroke's new vertices go away
    EXPECT_LT(session.mesh().vertex_count(), after_two);
    session.redo();  // and come back
    session.undo();
    session.set_brush(colour_brush());  // paint over the displaced region, new vertices included
    for (int i = 0; i < 8; ++i, ++samples) session.paint(pose_on_sphere(0.04 * i));
    session.end_stroke();
    on_screen = session.mesh();
    snapshot_bytes = full_snapshot_bytes(on_screen);
    // Closed without saving: what a crash leaves.
  }
  const std::uintmax_t journal_bytes = std::filesystem::file_size(journal_path(project));
  // Copying the whole mesh for each of the 22 displacement samples and 3 undo/redo steps would take 25
  // snapshots; the resize records take a small fraction of that.
  EXPECT_LT(journal_bytes, 3 * snapshot_bytes) << journal_bytes << " bytes for " << samples << " samples";

  Session recovered(project, test::fast_session_options());
  EXPECT_TRUE(recovered.recovery().replayed) << recovered.recovery().message;
  EXPECT_TRUE(recovered.recovery().journal.problem.empty()) << recovered.recovery().journal.problem;
  EXPECT_TRUE(identical(recovered.mesh(), on_screen));
}

// The icosphere with two UV charts (z < 0 and z >= 0 by face, planar maps of x and y side by side), so the
// equator's vertices are on a seam, and two textures on alternate faces.
Mesh textured_ball(int levels) {
  Mesh m = scanpaint::test::icosphere(levels);
  const auto n = static_cast<std::uint32_t>(m.vertex_count());
  for (int chart = 0; chart < 2; ++chart)
    for (std::uint32_t v = 0; v < n; ++v) {
      const Vec3f& p = m.positions[v];
      m.uvs.push_back(Vec2f(0.25f * (p.x() + 1.0f) + 0.5f * static_cast<float>(chart), 0.5f * (p.y() + 1.0f)));
    }
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const Triangle& t = m.triangles[f];
    const bool lower = m.positions[t[0]].z() + m.positions[t[1]].z() + m.positions[t[2]].z() < 0.0f;
    const std::uint32_t offset = lower ? n : 0;
    m.uv_triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    m.face_textures.push_back(static_cast<std::uint16_t>(f % 2));
  }
  m.textures.push_back(scanpaint::test::patterned_texture(8, 6, 3, "ball_a.png"));
  m.textures.push_back(scanpaint::test::patterned_texture(4, 4, 9, "ball_b.png"));
  return m;
}

// Displacement of a textured mesh splits faces with their texture coordinates: the journal records them in
// resize records (not whole-mesh copies), and recovery gives the mesh that was on screen bit for bit, UVs,
// seams and texture indices included, with an undo history that goes back to the saved mesh.
TEST(JournalResize, TexturedDisplacementIsJournaledCompactlyAndRecoveredWithItsUndo) {
  scanpaint::test::TempDir dir;
  const auto project = dir / "ball.scanpaint";
  Mesh saved;
  {
    Project p = new_project(textured_ball(4), dir / "ball.ply");
    auto session = Session::create(std::move(p), project, test::fast_session_options());
    saved = session->mesh();
  }
  Mesh on_screen;
  std::uintmax_t snapshot_bytes = 0;
  {
    Session session(project, test::fast_session_options());
    session.set_brush(pulling_brush());
    for (int i = 0; i < 12; ++i) session.paint(pose_on_sphere(0.01 * i));
    session.end_stroke();
    ASSERT_GT(session.mesh().uvs.size(), saved.uvs.size()) << "the pulls must split edges";
    for (int i = 0; i < 10; ++i) session.paint(pose_on_sphere(1.5 + 0.01 * i));
    session.end_stroke();
    session.undo();
    session.redo();
    session.undo();
    session.set_brush(colour_brush());
    for (int i = 0; i < 8; ++i) session.paint(pose_on_sphere(0.04 * i));
    session.end_stroke();
    on_screen = session.mesh();
    ASSERT_NO_THROW(on_screen.validate());
    snapshot_bytes = full_snapshot_bytes(on_screen) + on_screen.uvs.size() * sizeof(Vec2f) +
                     on_screen.face_count() * (sizeof(Triangle) + 2);
  }
  const std::uintmax_t journal_bytes = std::filesystem::file_size(journal_path(project));
  EXPECT_LT(journal_bytes, 3 * snapshot_bytes) << journal_bytes << " bytes";

  Session recovered(project, test::fast_session_options());
  EXPECT_TRUE(recovered.recovery().replayed) << recovered.recovery().message;
  EXPECT_TRUE(recovered.recovery().journal.problem.empty()) << recovered.recovery().journal.problem;
  EXPECT_TRUE(recovered.recovery().journal.history_note.empty()) << recovered.recovery().journal.history_note;
  EXPECT_TRUE(identical(recovered.mesh(), on_screen));
  // Two steps (the first pull, the colour stroke) undo to the saved mesh, texture coordinates included.
  EXPECT_EQ(recovered.canvas().history().undo_depth(), 2u);
  recovered.undo();
  recovered.undo();
  EXPECT_TRUE(identical(recovered.mesh(), saved));
  recovered.redo();
  recovered.redo();
  EXPECT_TRUE(identical(recovered.mesh(), on_screen));
}

TEST(JournalResize, ATornResizeRecordIsDroppedAndTheRestRecovers) {
  scanpaint::test::TempDir dir;
  io::write_mesh(scanpaint::test::icosphere(3), dir / "ball.ply");
  Session::create(dir / "ball.ply", dir / "ball.scanpaint", test::fast_session_options());
  const auto project = dir / "ball.scanpaint";
  Mesh after_first_stroke;
  {
    Session session(project, test::fast_session_options());
    session.set_brush(pulling_brush());
    for (int i = 0; i < 6; ++i) session.paint(pose_on_sphere(0.01 * i));
    session.end_stroke();
    after_first_stroke = session.mesh();
    EXPECT_GT(after_first_stroke.vertex_count(), scanpaint::test::icosphere(3).vertex_count());
    session.paint(pose_on_sphere(2.0));  // one more resize record, about to be torn
  }
  const auto path = journal_path(project);
  std::string bytes = test::read_bytes(path);
  ASSERT_GT(bytes.size(), 40u);
  bytes.erase(bytes.size() - 7);
  test::write_bytes(path, bytes);
  Session recovered(project, test::fast_session_options());
  EXPECT_TRUE(recovered.recovery().replayed);
  EXPECT_FALSE(recovered.recovery().journal.problem.empty());
  EXPECT_TRUE(identical(recovered.mesh(), after_first_stroke));
}

}  // namespace
}  // namespace scanpaint::session
