// Undo after recovery: replay rebuilds the canvas's undo and redo stacks from the journal's groups. The truth
// is the canvas that wrote the journal: after replay, undoing and redoing every step on a canvas holding the
// rebuilt history gives the same meshes, bit for bit, as on the original canvas, through paint strokes, a
// coefficient array appearing mid-session, displacement strokes that split edges (resize records), undo,
// redo and a stroke left open.

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <string>

#include "fuzz/session_mesh.h"
#include "paint/canvas.h"
#include "session/crc32.h"
#include "session/journal.h"
#include "session_test_support.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::session {
namespace {

using test::identical;

paint::Brush paint_brush(Rgba8 color, bool specular) {
  paint::Brush b;
  b.shape.radius = 0.3f;
  b.filter.kind = paint::FilterKind::blend;
  b.filter.alpha = 0.6f;
  b.channels.specular = specular;
  b.source = std::make_shared<paint::SolidColor>(color);
  return b;
}

paint::Brush displace_brush() {
  paint::Brush b;
  b.shape.radius = 0.35f;
  b.displace = paint::Displacement{0.08f, 1, 0.2f};
  return b;
}

paint::BrushPose history_pose(int i) {
  const float a = 0.35f * static_cast<float>(i);
  const Vec3f p(std::cos(a), std::sin(a), 0.3f * std::sin(0.7f * a));
  return paint::BrushPose::pointing(1.05f * p.normalized(), -p.normalized());
}

// A canvas painting into a journal, as Session does it.
struct Recorder {
  Mesh base, mesh;
  std::unique_ptr<JournalWriter> journal;
  std::unique_ptr<paint::Canvas> canvas;
  int sample = 0;

  explicit Recorder(const std::filesystem::path& path) {
    base = scanpaint::test::icosphere(2);
    compute_vertex_normals(base);
    base.ensure_colors();
    mesh = base;
    journal = std::make_unique<JournalWriter>(path, JournalBase::of(9, base), test::unsynced_journal_options());
    canvas = std::make_unique<paint::Canvas>(mesh, paint_brush({200, 10, 10, 255}, false));
    journal->sync_arrays(mesh);
  }
  void stroke(int samples, bool end = true) {
    for (int i = 0; i < samples; ++i) journal->append(mesh, canvas->paint(history_pose(sample++)));
    if (end) {
      canvas->end_stroke();
      journal->end_group(GroupKind::stroke);
    }
  }
  void brush(const paint::Brush& b) {
    canvas->set_brush(b);
    journal->sync_arrays(mesh);
  }
  void undo() {
    const paint::ChangeSet& changes = canvas->undo();
    journal->append(mesh, changes);
    if (!changes.empty()) journal->end_group(GroupKind::undo);
  }
  void redo() {
    const paint::ChangeSet& changes = canvas->redo();
    journal->append(mesh, changes);
    if (!changes.empty()) journal->end_group(GroupKind::redo);
  }
};

// Undoes everything on both canvases, then redoes everything, comparing the meshes after every step.
void expect_same_history(paint::Canvas& original, paint::Canvas& rebuilt, std::size_t at_least) {
  std::size_t undos = 0;
  while (original.can_undo()) {
    ASSERT_TRUE(rebuilt.can_undo()) << "the rebuilt history ends after " << undos << " undos";
    original.undo();
    rebuilt.undo();
    ++undos;
    ASSERT_TRUE(identical(rebuilt.mesh(), original.mesh())) << "after undo " << undos;
  }
  EXPECT_FALSE(rebuilt.can_undo());
  EXPECT_GE(undos, at_least);
  std::size_t redos = 0;
  while (original.can_redo()) {
    ASSERT_TRUE(rebuilt.can_redo()) << "the rebuilt history ends after " << redos << " redos";
    original.redo();
    rebuilt.redo();
    ++redos;
    ASSERT_TRUE(identical(rebuilt.mesh(), original.mesh())) << "after redo " << redos;
  }
  EXPECT_FALSE(rebuilt.can_redo());
  EXPECT_EQ(redos, undos);
}

// ends_open: the journal stops in the middle of a stroke (recovery finishes it, which clears the redo
// stack); otherwise it stops after two undos, with two steps on the redo stack.
void check_rebuilt_history(bool ends_open) {
  scanpaint::test::TempDir dir;
  const auto path = dir / "j";
  Recorder rec(path);
  rec.stroke(6);
  rec.brush(paint_brush({10, 200, 40, 255}, true));  // the coefficient array appears
  ASSERT_TRUE(rec.mesh.has_materials());
  rec.stroke(5);
  rec.undo();
  rec.stroke(4);
  rec.brush(displace_brush());
  rec.stroke(4);
  ASSERT_GT(rec.mesh.vertex_count(), rec.base.vertex_count()) << "the displacement split no edge";
  rec.undo();  // shrinks the mesh again
  rec.redo();  // and grows it
  rec.stroke(3);
  rec.undo();
  rec.undo();  // two steps on the redo stack, the displacement among them
  if (ends_open) {
    rec.redo();
    rec.brush(paint_brush({30, 30, 220, 255}, false));
    rec.stroke(3, /*end=*/false);  // in progress when the journal stops
  }
  rec.journal.reset();

  const std::string bytes = test::read_bytes(path);
  Mesh mesh = rec.base;
  paint::UndoHistory history(paint::CanvasOptions{}.undo_budget_bytes);
  ReplayOptions options;
  options.history = &history;
  const JournalReplay replay = replay_journal(bytes, "j", mesh, options);
  ASSERT_TRUE(replay.clean()) << replay.problem;
  EXPECT_EQ(replay.open_group, ends_open);
  EXPECT_TRUE(replay.history_note.empty()) << replay.history_note;
  ASSERT_TRUE(identical(mesh, rec.mesh));

  rec.canvas->end_stroke();  // recovery finishes the stroke in progress
  EXPECT_EQ(history.undo_depth(), rec.canvas->history().undo_depth());
  EXPECT_EQ(history.redo_depth(), rec.canvas->history().redo_depth());
  EXPECT_EQ(history.redo_depth(), ends_open ? 0u : 2u);
  paint::Canvas rebuilt(mesh, displace_brush());
  rebuilt.replace_history(std::move(history));
  // Redo first what the journal left on the redo stack, then undo and redo everything.
  while (rec.canvas->can_redo()) {
    ASSERT_TRUE(rebuilt.can_redo());
    rec.canvas->redo();
    rebuilt.redo();
    ASSERT_TRUE(identical(rebuilt.mesh(), rec.canvas->mesh()));
  }
  expect_same_history(*rec.canvas, rebuilt, 4);
}

TEST(JournalHistory, RebuiltUndoAndRedoMatchTheCanvasThatWroteTheJournal) { check_rebuilt_history(false); }

TEST(JournalHistory, AStrokeLeftOpenBecomesTheNewestStep) { check_rebuilt_history(true); }

TEST(JournalHistory, AnUndoTheHistoryDoesNotExplainClearsIt) {
  scanpaint::test::TempDir dir;
  Recorder rec(dir / "j");
  rec.stroke(4);
  // A group that says it is an undo but paints somewhere else (a journal from a faulty writer).
  for (int i = 0; i < 3; ++i) rec.journal->append(rec.mesh, rec.canvas->paint(history_pose(10 + i)));
  rec.canvas->end_stroke();
  rec.journal->end_group(GroupKind::undo);
  const Mesh before_last = rec.mesh;
  rec.stroke(2);
  rec.journal.reset();

  Mesh mesh = rec.base;
  paint::UndoHistory history(std::size_t{64} << 20);
  ReplayOptions options;
  options.history = &history;
  const JournalReplay replay = replay_journal(test::read_bytes(dir / "j"), "j", mesh, options);
  ASSERT_TRUE(replay.clean()) << replay.problem;
  EXPECT_TRUE(identical(mesh, rec.mesh));  // the paint itself is all there
  EXPECT_NE(replay.history_note.find("an undo the history does not explain"), std::string::npos) << replay.history_note;
  EXPECT_EQ(history.undo_depth(), 1u);  // only the stroke after the bad group
  EXPECT_EQ(history.redo_depth(), 0u);
  paint::Canvas rebuilt(mesh, paint_brush({1, 2, 3, 255}, false));
  rebuilt.replace_history(std::move(history));
  rebuilt.undo();
  EXPECT_TRUE(identical(rebuilt.mesh(), before_last));
  EXPECT_FALSE(rebuilt.can_undo());
}

// Rewrites a version-2 journal as version 1 wrote it: header version 1, group ends without a kind.
std::string as_version_1(const std::string& v2) {
  std::string out = v2.substr(0, kJournalHeaderBytes);
  const std::uint32_t one = 1;
  std::memcpy(out.data() + 8, &one, 4);
  const std::uint32_t header_crc = crc32(out.data(), kJournalHeaderBytes - 4);
  std::memcpy(out.data() + kJournalHeaderBytes - 4, &header_crc, 4);
  std::size_t at = kJournalHeaderBytes;
  while (at < v2.size()) {
    std::uint32_t length;
    std::memcpy(&length, v2.data() + at, 4);
    std::string record = v2.substr(at, 5 + length);
    if (record[4] == 3) {  // group end: time only
      record.resize(5 + 8);
      const std::uint32_t shorter = 8;
      std::memcpy(record.data(), &shorter, 4);
    }
    const std::uint32_t crc = crc32(record.data(), record.size());
    out += record;
    out.append(reinterpret_cast<const char*>(&crc), 4);
    at += 9 + length;
  }
  return out;
}

TEST(JournalHistory, AVersion1JournalReplaysWithoutAHistory) {
  scanpaint::test::TempDir dir;
  Recorder rec(dir / "j");
  rec.stroke(4);
  rec.stroke(3);
  rec.undo();
  rec.journal.reset();
  const std::string v1 = as_version_1(test::read_bytes(dir / "j"));
  Mesh mesh = rec.base;
  paint::UndoHistory history(std::size_t{64} << 20);
  ReplayOptions options;
  options.history = &history;
  const JournalReplay replay = replay_journal(v1, "j", mesh, options);
  ASSERT_TRUE(replay.clean()) << replay.problem;
  EXPECT_EQ(replay.header.version, 1u);
  EXPECT_EQ(replay.groups, 3u);
  EXPECT_TRUE(identical(mesh, rec.mesh));
  EXPECT_NE(replay.history_note.find("version-1"), std::string::npos) << replay.history_note;
  EXPECT_FALSE(history.can_undo());
  EXPECT_FALSE(history.can_redo());
}

TEST(JournalHistory, AJournalWrittenByTheVersion1BuildStillReplays) {
  // fuzz/corpus/journal/strokes-v1.journal: written by the version-1 build on the fuzz mesh.
  const auto path = std::filesystem::path(SCANPAINT_SOURCE_DIR) / "fuzz" / "corpus" / "journal" / "strokes-v1.journal";
  const std::string bytes = test::read_bytes(path);
  Mesh mesh = fuzz::journal_fuzz_mesh();
  mesh.materials.clear();  // as the seed's session began
  paint::UndoHistory history(std::size_t{64} << 20);
  ReplayOptions options{false};
  options.history = &history;
  const JournalReplay replay = replay_journal(bytes, path, mesh, options);
  EXPECT_TRUE(replay.clean()) << replay.problem;
  EXPECT_EQ(replay.header.version, 1u);
  EXPECT_EQ(replay.groups, 3u);
  EXPECT_GT(replay.change_records, 3u);
  EXPECT_TRUE(mesh.has_materials());
  EXPECT_FALSE(history.can_undo());
}

TEST(JournalHistory, AVersion1JournalResumedStaysVersion1) {
  scanpaint::test::TempDir dir;
  Recorder rec(dir / "j");
  rec.stroke(4);
  rec.journal.reset();
  const std::string v1 = as_version_1(test::read_bytes(dir / "j"));
  { std::ofstream(dir / "j", std::ios::binary | std::ios::trunc) << v1; }
  Mesh mesh = rec.base;
  const JournalReplay first = replay_journal(v1, "j", mesh);
  ASSERT_TRUE(first.clean());
  auto writer = JournalWriter::resume(dir / "j", first.good_bytes, mesh, test::unsynced_journal_options());
  paint::Canvas canvas(mesh, paint_brush({5, 5, 5, 255}, false));
  writer->append(mesh, canvas.paint(history_pose(40)));
  canvas.end_stroke();
  writer->end_group(GroupKind::stroke);
  writer.reset();
  Mesh again = rec.base;
  const JournalReplay second = replay_journal(test::read_bytes(dir / "j"), "j", again);
  EXPECT_TRUE(second.clean()) << second.problem;
  EXPECT_EQ(second.header.version, 1u);
  EXPECT_EQ(second.groups, 2u);
  EXPECT_TRUE(identical(again, mesh));
}

}  // namespace
}  // namespace scanpaint::session
