#include "session/session.h"

#include <gtest/gtest.h>

#include "core/errors.h"
#include "io/mesh_io.h"
#include "scripted_painting.h"
#include "session/hash.h"
#include "session_test_support.h"
#include "support/temp_dir.h"

namespace scanpaint::session {
namespace {

using test::identical;

std::filesystem::path make_project(const scanpaint::test::TempDir& dir) {
  io::write_mesh(test::script_mesh(), dir / "ball.ply");
  Session::create(dir / "ball.ply", dir / "ball.scanpaint", test::fast_session_options());
  return dir / "ball.scanpaint";
}

TEST(Session, UnsavedPaintingIsRecoveredBitForBit) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  Mesh painted;
  {
    Session session(path, test::fast_session_options());
    EXPECT_FALSE(session.recovery().journal_found);
    for (int i = 0; i < 70; ++i) test::script_step(session, i);
    painted = session.mesh();
    // Closed without saving: what a crash leaves.
  }
  ASSERT_TRUE(inspect_journal(path));
  EXPECT_GT(inspect_journal(path)->change_records, 0u);
  Session recovered(path, test::fast_session_options());
  EXPECT_TRUE(recovered.recovery().journal_found);
  EXPECT_TRUE(recovered.recovery().replayed);
  EXPECT_NE(recovered.recovery().message.find("recovered"), std::string::npos) << recovered.recovery().message;
  EXPECT_TRUE(identical(recovered.mesh(), painted));
}

TEST(Session, PaintingGoesOnInTheRecoveredJournal) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  // Interrupted at a stroke boundary (reopening ends the stroke in progress).
  {
    Session session(path, test::fast_session_options());
    for (int i = 0; i < 2 * test::kSamplesPerStroke + 5; ++i) test::script_step(session, i);
  }
  Mesh painted;
  {
    Session session(path, test::fast_session_options());
    EXPECT_TRUE(session.recovery().replayed);
    // The brush of the stroke in progress came back with the recovery.
    EXPECT_FLOAT_EQ(session.canvas().brush().shape.radius, test::script_brush(2).shape.radius);
    EXPECT_EQ(session.canvas().brush().channels.specular, test::script_brush(2).channels.specular);
    session.end_stroke();
  }
  {
    Session session(path, test::fast_session_options());
    for (int i = 3 * test::kSamplesPerStroke; i < 90; ++i) test::script_step(session, i);
    painted = session.mesh();
  }
  // The reference: the same 90 samples in one uninterrupted session.
  scanpaint::test::TempDir other;
  const auto reference_path = make_project(other);
  Session reference(reference_path, test::fast_session_options());
  for (int i = 0; i < 90; ++i)
    if (i < 2 * test::kSamplesPerStroke + 5 || i >= 3 * test::kSamplesPerStroke) test::script_step(reference, i);
  EXPECT_TRUE(identical(painted, reference.mesh()));
  Session recovered(path, test::fast_session_options());
  EXPECT_TRUE(identical(recovered.mesh(), painted));
}

TEST(Session, UndoAndRedoReachBackAcrossARecovery) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  // Five strokes (the script undoes one at the start of the fifth), then a stroke in progress.
  const int samples = 5 * test::kSamplesPerStroke + 7;
  {
    Session session(path, test::fast_session_options());
    for (int i = 0; i < samples; ++i) test::script_step(session, i);
  }  // closed without saving
  scanpaint::test::TempDir other;
  Session reference(make_project(other), test::fast_session_options());
  for (int i = 0; i < samples; ++i) test::script_step(reference, i);
  reference.end_stroke();

  auto session = std::make_unique<Session>(path, test::fast_session_options());
  Session& recovered = *session;
  ASSERT_TRUE(recovered.recovery().replayed);
  EXPECT_EQ(recovered.recovery().message.find("undo reaches back"), std::string::npos) << recovered.recovery().message;
  ASSERT_TRUE(identical(recovered.mesh(), reference.mesh()));
  ASSERT_EQ(recovered.canvas().history().undo_depth(), reference.canvas().history().undo_depth());
  int undos = 0;
  while (reference.canvas().can_undo()) {
    ASSERT_TRUE(recovered.canvas().can_undo()) << "after " << undos << " undos";
    reference.undo();
    recovered.undo();
    ++undos;
    ASSERT_TRUE(identical(recovered.mesh(), reference.mesh())) << "after undo " << undos;
  }
  EXPECT_FALSE(recovered.canvas().can_undo());
  EXPECT_GE(undos, 5);
  for (int i = 0; i < undos; ++i) {
    recovered.redo();
    reference.redo();
  }
  EXPECT_TRUE(identical(recovered.mesh(), reference.mesh()));
  // Those undos and redos were journaled as well: a second recovery gives the same state and history.
  const Mesh now = recovered.mesh();
  const std::size_t depth = recovered.canvas().history().undo_depth();
  session.reset();
  Session again(path, test::fast_session_options());
  EXPECT_TRUE(identical(again.mesh(), now));
  EXPECT_EQ(again.canvas().history().undo_depth(), depth);
}

TEST(Session, DiscardSetsTheJournalAside) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  const Mesh saved = load_project(path).mesh;
  {
    Session session(path, test::fast_session_options());
    for (int i = 0; i < 10; ++i) test::script_step(session, i);
  }
  SessionOptions discard = test::fast_session_options();
  discard.recovery = Recovery::discard;
  Session session(path, discard);
  EXPECT_TRUE(session.recovery().journal_found);
  EXPECT_FALSE(session.recovery().replayed);
  EXPECT_TRUE(std::filesystem::exists(session.recovery().set_aside));
  // The saved mesh plus what the canvas adds on opening (white colours, normals).
  Mesh expected = saved;
  expected.ensure_colors();
  compute_vertex_normals(expected);
  EXPECT_TRUE(identical(session.mesh(), expected));
}

TEST(Session, SaveStartsAFreshJournal) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  Mesh painted;
  {
    Session session(path, test::fast_session_options());
    for (int i = 0; i < 50; ++i) test::script_step(session, i);
    session.save();
    painted = session.mesh();
    EXPECT_EQ(session.project().brushes.size(), 1u);
  }
  const auto journal = inspect_journal(path);
  ASSERT_TRUE(journal);
  EXPECT_EQ(journal->change_records, 0u);
  Session reopened(path, test::fast_session_options());
  EXPECT_FALSE(reopened.recovery().journal_found);
  EXPECT_TRUE(identical(reopened.mesh(), painted));
  EXPECT_EQ(reopened.canvas().brush().channels.specular, test::script_brush(2).channels.specular);
}

TEST(Session, FailedSaveKeepsTheOldFileAndTheJournal) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  const std::string before = test::read_bytes(path);
  const int status = test::in_child([&] {
    Session session(path, test::fast_session_options());
    for (int i = 0; i < 60; ++i) test::script_step(session, i);
    // Lose the right to create files in the project's directory (root ignores permissions, so become
    // nobody); the journal, already open, goes on.
    if (geteuid() == 0 && setuid(65534) != 0) return 77;
    try {
      session.save();
      return 2;
    } catch (const IoError&) {
    }
    for (int i = 60; i < 64; ++i) test::script_step(session, i);
    test::write_bytes("/tmp/scanpaint-session-test-expected-" + std::to_string(getppid()),
                      std::string(reinterpret_cast<const char*>(session.mesh().colors.data()),
                                  session.mesh().colors.size() * sizeof(Rgba8)));
    return 0;
  });
  if (status == 77) GTEST_SKIP() << "cannot drop privileges";
  ASSERT_EQ(status, 0) << "2: the save did not fail";
  EXPECT_EQ(test::read_bytes(path), before);
  Session recovered(path, test::fast_session_options());
  ASSERT_TRUE(recovered.recovery().replayed) << recovered.recovery().message;
  const std::string colours(reinterpret_cast<const char*>(recovered.mesh().colors.data()),
                            recovered.mesh().colors.size() * sizeof(Rgba8));
  const std::string expected_path = "/tmp/scanpaint-session-test-expected-" + std::to_string(getpid());
  EXPECT_EQ(colours, test::read_bytes(expected_path));
  std::filesystem::remove(expected_path);
}

TEST(Session, JournalOfAnotherSaveIsSetAsideNotReplayed) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  {
    Session session(path, test::fast_session_options());
    for (int i = 0; i < 10; ++i) test::script_step(session, i);
  }
  const std::string stale = test::read_bytes(journal_path(path));
  {
    Session session(path, test::fast_session_options());
    session.save();
  }
  // A crash between the project's rename and the journal's replacement leaves this pair.
  test::write_bytes(journal_path(path), stale);
  const Mesh saved = load_project(path).mesh;
  Session session(path, test::fast_session_options());
  EXPECT_TRUE(session.recovery().journal_found);
  EXPECT_FALSE(session.recovery().replayed);
  EXPECT_NE(session.recovery().message.find("another save"), std::string::npos) << session.recovery().message;
  EXPECT_TRUE(identical(session.mesh(), saved));
}

TEST(Session, SettingsAloneAreRecovered) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  {
    Session session(path, test::fast_session_options());
    session.project().tracker.source = "opentrack";
    session.project().tracker.device = "10.0.0.2:5555";
    session.settings_changed();
  }
  Session recovered(path, test::fast_session_options());
  EXPECT_TRUE(recovered.recovery().replayed) << recovered.recovery().message;
  EXPECT_EQ(recovered.project().tracker.device, "10.0.0.2:5555");
}

TEST(Session, GarbageJournalIsSetAside) {
  scanpaint::test::TempDir dir;
  const auto path = make_project(dir);
  test::write_bytes(journal_path(path), "this is not a journal");
  Session session(path, test::fast_session_options());
  EXPECT_FALSE(session.recovery().replayed);
  EXPECT_EQ(test::read_bytes(session.recovery().set_aside), "this is not a journal");
}

TEST(Session, RefusesAProjectThatIsNotOne) {
  scanpaint::test::TempDir dir;
  test::write_bytes(dir / "x.scanpaint", "ply\nformat ascii 1.0\n");
  EXPECT_THROW(Session(dir / "x.scanpaint", test::fast_session_options()), IoError);
  EXPECT_THROW(Session(dir / "missing.scanpaint", test::fast_session_options()), IoError);
}

}  // namespace
}  // namespace scanpaint::session
