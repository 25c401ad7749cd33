// The curve network in the project file and the journal (session/curve_history.h): saved and read back,
// bad CURV chunks refused naming the byte, and every curve stroke, undo, redo and replace recovered after
// a crash, with the curve tool's undo history.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "scripted_curves.h"
#include "scripted_painting.h"
#include "session/curve_history.h"
#include "session/project.h"
#include "session/session.h"
#include "session_test_support.h"
#include "support/temp_dir.h"

namespace scanpaint::session {
namespace {

std::filesystem::path make_curve_project(const scanpaint::test::TempDir& dir) {
  io::write_mesh(test::script_mesh(), dir / "ball.ply");
  Session::create(dir / "ball.ply", dir / "ball.scanpaint", test::fast_session_options());
  return dir / "ball.scanpaint";
}

TEST(CurveHistory, UndoRedoAndReplaceAsTheCurveToolDoes) {
  CurveHistory h;
  h.stroke({{1, 2}, {3, 4, 5}});
  h.stroke({{6, 7}});
  EXPECT_EQ(h.curves.size(), 3u);
  EXPECT_TRUE(h.undo_stroke());
  EXPECT_EQ(h.curves, (std::vector<CurveChain>{{1, 2}, {3, 4, 5}}));
  EXPECT_TRUE(h.undo_stroke());
  EXPECT_TRUE(h.curves.empty());
  EXPECT_FALSE(h.undo_stroke());
  EXPECT_TRUE(h.redo_stroke());
  EXPECT_EQ(h.curves, (std::vector<CurveChain>{{1, 2}, {3, 4, 5}}));
  h.stroke({{8, 9}});  // a new stroke drops the redo step
  EXPECT_FALSE(h.redo_stroke());
  h.replace({{10, 11}});
  EXPECT_EQ(h.curves, (std::vector<CurveChain>{{10, 11}}));
  EXPECT_FALSE(h.undo_stroke());
}

TEST(CurveProject, CurvesRoundTripAndAProjectWithoutCurvesHasNoCurvChunk) {
  Project p = new_project(test::script_mesh(), "ball.ply");
  const std::string plain = encode_project(p);
  EXPECT_EQ(plain.find("CURV"), std::string::npos);
  p.curves = {test::chain_of_faces(p.mesh, 3, 1), test::chain_of_faces(p.mesh, 40, 5)};
  ASSERT_GT(p.curves[1].size(), 3u);
  const std::string bytes = encode_project(p);
  const Project back = decode_project(bytes, "ball.scanpaint");
  EXPECT_EQ(back.curves, p.curves);
  EXPECT_TRUE(test::identical(back.mesh, p.mesh));
}

TEST(CurveProject, BadCurvesAreCleanErrors) {
  Project p = new_project(test::script_mesh(), "ball.ply");
  // A vertex out of range, and two vertices that share no edge: refused when encoding (InvalidInput)...
  p.curves = {{0, static_cast<std::uint32_t>(p.mesh.vertex_count())}};
  EXPECT_THROW(encode_project(p), InvalidInput);
  const Triangle& t = p.mesh.triangles[0];
  std::uint32_t far = 0;
  while (far == t[0] || far == t[1] || far == t[2] ||
         (p.mesh.positions[far] - p.mesh.positions[t[0]]).norm() < 0.5f)
    ++far;
  p.curves = {{t[0], far}};
  try {
    encode_project(p);
    ADD_FAILURE() << "a chain across no edge was written";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("share no mesh edge"), std::string::npos) << e.what();
  }
  // ...and, in a file, when reading (IoError naming the chunk): every truncation and every byte flipped
  // in the CURV chunk is a clean error, never a crash.
  p.curves = {test::chain_of_faces(p.mesh, 3, 4)};
  const std::string good = encode_project(p);
  const std::size_t curv = good.find("CURV");
  ASSERT_NE(curv, std::string::npos);
  for (std::size_t n = curv; n < good.size(); ++n)
    EXPECT_THROW(decode_project(std::string_view(good).substr(0, n), "cut.scanpaint"), IoError) << n;
  for (std::size_t i = curv; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x5a);
    EXPECT_THROW(decode_project(bad, "flip.scanpaint"), IoError) << i;
  }
}

TEST(CurveSession, SavedCurvesComeBackWithTheProject) {
  scanpaint::test::TempDir dir;
  const auto path = make_curve_project(dir);
  CurveHistory model;
  {
    Session session(path, test::fast_session_options());
    for (int op = 0; op < 8; ++op) test::curve_op(session, model, op);
    session.save();
  }
  Session reopened(path, test::fast_session_options());
  EXPECT_FALSE(reopened.recovery().journal_found);
  EXPECT_EQ(reopened.curves().curves, model.curves);
  EXPECT_EQ(reopened.project().curves, model.curves);
}

TEST(CurveSession, UnsavedCurvesAndTheirUndoHistoryAreRecovered) {
  scanpaint::test::TempDir dir;
  const auto path = make_curve_project(dir);
  CurveHistory model;
  {
    Session session(path, test::fast_session_options());
    for (int op = 0; op < 10; ++op) test::curve_op(session, model, op);
    EXPECT_EQ(session.curves(), model);
    // Closed without saving: what a crash leaves.
  }
  {
    Session recovered(path, test::fast_session_options());
    EXPECT_TRUE(recovered.recovery().journal_found);
    EXPECT_TRUE(recovered.recovery().replayed);
    EXPECT_NE(recovered.recovery().message.find("curve"), std::string::npos) << recovered.recovery().message;
    EXPECT_EQ(recovered.curves(), model);  // curves, undo and redo steps
    // Undo goes on from the recovered history, into the same journal.
    ASSERT_TRUE(model.undo_stroke());
    EXPECT_TRUE(recovered.curves_undo());
    EXPECT_EQ(recovered.curves(), model);
  }
  Session again(path, test::fast_session_options());
  EXPECT_EQ(again.curves(), model);
}

TEST(CurveSession, UndoOfAStrokeSavedBeforeIsRecoveredToo) {
  scanpaint::test::TempDir dir;
  const auto path = make_curve_project(dir);
  CurveHistory model;
  {
    Session session(path, test::fast_session_options());
    for (int op = 0; op < 4; ++op) test::curve_op(session, model, op);
    session.save();  // the journal starts afresh: the undo below refers to a stroke before it
    ASSERT_TRUE(model.undo_stroke());
    ASSERT_TRUE(session.curves_undo());
    ASSERT_TRUE(model.redo_stroke());
    ASSERT_TRUE(session.curves_redo());
    ASSERT_TRUE(model.undo_stroke());
    ASSERT_TRUE(session.curves_undo());
  }
  Session recovered(path, test::fast_session_options());
  EXPECT_TRUE(recovered.recovery().replayed);
  EXPECT_EQ(recovered.curves().curves, model.curves);
}

TEST(CurveSession, CurvesWithPaintAndATornTailRecoverToAPrefix) {
  scanpaint::test::TempDir dir;
  const auto path = make_curve_project(dir);
  // The states after each op, to compare a recovered prefix with.
  std::vector<std::vector<CurveChain>> states{{}};
  CurveHistory model;
  std::string journal;
  {
    Session session(path, test::fast_session_options());
    for (int op = 0; op < 14; ++op) {
      test::script_step(session, op);  // paint between the curve records
      test::curve_op(session, model, op);
      states.push_back(model.curves);
    }
    journal = test::read_bytes(journal_path(path));
  }
  const std::string project_bytes = test::read_bytes(path);
  // Cut the journal at many places: recovery gives one of the states, never a mix, and never throws.
  std::mt19937 rng(19);
  std::vector<std::size_t> cuts{journal.size(), journal.size() - 1, journal.size() - 5};
  for (int i = 0; i < 40; ++i) cuts.push_back(kJournalHeaderBytes + rng() % (journal.size() - kJournalHeaderBytes));
  for (const std::size_t cut : cuts) {
    test::write_bytes(path, project_bytes);
    test::write_bytes(journal_path(path), std::string_view(journal).substr(0, cut));
    Session recovered(path, test::fast_session_options());
    const auto& curves = recovered.curves().curves;
    EXPECT_NE(std::find(states.begin(), states.end(), curves), states.end()) << "cut at " << cut;
    if (cut == journal.size()) EXPECT_EQ(curves, model.curves);
  }
}

}  // namespace
}  // namespace scanpaint::session
