#include "session/journal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

#include "core/errors.h"
#include "paint/canvas.h"
#include "session/hash.h"
#include "session_test_support.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::session {
namespace {

using test::identical;

paint::Brush brush(float radius, Rgba8 color, bool specular = false) {
  paint::Brush b;
  b.shape.radius = radius;
  b.filter.kind = paint::FilterKind::blend;
  b.filter.alpha = 0.6f;
  b.channels.specular = specular;
  b.source = std::make_shared<paint::SolidColor>(color);
  return b;
}

paint::BrushPose pose(int i) {
  const float a = 0.3f * static_cast<float>(i);
  const Vec3f p(std::cos(a), std::sin(a), 0.3f * std::sin(0.7f * a));
  return paint::BrushPose::pointing(1.05f * p.normalized(), -p.normalized());
}

// A journal of real painting, with the mesh and the journal size after every record-producing step.
struct Recorded {
  Mesh base;
  std::vector<Mesh> states;         // states[k]: the mesh after the k-th step
  std::vector<std::uint64_t> ends;  // journal size after the k-th step
  std::string bytes;
};

Recorded record_session(const std::filesystem::path& path) {
  Recorded r;
  r.base = scanpaint::test::icosphere(2);  // no colours, no normals: the canvas adds them
  Mesh mesh = r.base;
  JournalWriter journal(path, JournalBase::of(7, r.base), test::unsynced_journal_options());
  paint::Canvas canvas(mesh, brush(0.3f, {200, 10, 10, 255}));
  auto step = [&] {
    r.states.push_back(mesh);
    r.ends.push_back(journal.stats().bytes);
  };
  journal.sync_arrays(mesh);
  step();
  for (int i = 0; i < 12; ++i) {
    journal.append(mesh, canvas.paint(pose(i)));
    step();
  }
  canvas.end_stroke();
  journal.end_group(GroupKind::stroke);
  canvas.set_brush(brush(0.25f, {10, 220, 30, 255}, true));  // coefficients appear
  journal.sync_arrays(mesh);
  step();
  for (int i = 12; i < 20; ++i) {
    journal.append(mesh, canvas.paint(pose(i)));
    step();
  }
  canvas.end_stroke();
  journal.end_group(GroupKind::stroke);
  journal.append(mesh, canvas.undo());
  step();
  journal.end_group(GroupKind::undo);
  journal.append(mesh, canvas.redo());
  step();
  journal.end_group(GroupKind::redo);
  r.bytes = test::read_bytes(path);
  return r;
}

TEST(Journal, ReplayGivesThePaintedMeshBitForBit) {
  scanpaint::test::TempDir dir;
  const Recorded r = record_session(dir / "j");
  ASSERT_GT(r.states.back().colors.size(), 0u);
  ASSERT_TRUE(r.states.back().has_materials());
  ASSERT_FALSE(identical(r.states.back(), r.base));
  Mesh mesh = r.base;
  const JournalReplay replay = replay_journal(r.bytes, "j", mesh);
  EXPECT_TRUE(replay.clean()) << replay.problem;
  EXPECT_EQ(replay.good_bytes, r.bytes.size());
  EXPECT_EQ(replay.groups, 4u);
  EXPECT_EQ(replay.header.project_id, 7u);
  EXPECT_TRUE(identical(mesh, r.states.back()));
}

TEST(Journal, EveryTruncationRecoversExactlyTheLastCompleteRecord) {
  scanpaint::test::TempDir dir;
  const Recorded r = record_session(dir / "j");
  for (std::size_t cut = kJournalHeaderBytes; cut <= r.bytes.size(); cut += 1 + (cut % 5)) {
    Mesh mesh = r.base;
    const JournalReplay replay = replay_journal(std::string_view(r.bytes).substr(0, cut), "j", mesh);
    // The state of the last step whose records all lie before the cut.
    const auto step = std::upper_bound(r.ends.begin(), r.ends.end(), cut) - r.ends.begin();
    const Mesh& expected = step == 0 ? r.base : r.states[static_cast<std::size_t>(step) - 1];
    ASSERT_TRUE(identical(mesh, expected)) << "cut at " << cut;
    ASSERT_EQ(replay.good_bytes + replay.dropped_bytes, cut);
    if (std::find(r.ends.begin(), r.ends.end(), cut) == r.ends.end() && replay.dropped_bytes > 0) {
      EXPECT_NE(replay.problem.find("torn record"), std::string::npos) << replay.problem;
    }
  }
}

TEST(Journal, CorruptedRecordStopsReplayAtTheRecordBefore) {
  scanpaint::test::TempDir dir;
  const Recorded r = record_session(dir / "j");
  for (std::size_t k = 2; k + 1 < r.ends.size(); k += 3) {
    // Flip a byte in the middle of step k's records.
    std::string bytes = r.bytes;
    const std::size_t at = (r.ends[k - 1] + r.ends[k]) / 2;
    bytes[at] = static_cast<char>(bytes[at] ^ 0x10);
    Mesh mesh = r.base;
    const JournalReplay replay = replay_journal(bytes, "j", mesh);
    EXPECT_FALSE(replay.clean());
    EXPECT_LE(replay.good_bytes, at);
    EXPECT_GE(replay.good_bytes, r.ends[k - 1]);
    EXPECT_TRUE(identical(mesh, r.states[k - 1])) << "corruption in step " << k;
  }
}

TEST(Journal, BadHeadersAndOtherBasesAreRefusedWithoutTouchingTheMesh) {
  scanpaint::test::TempDir dir;
  const Recorded r = record_session(dir / "j");
  Mesh mesh = r.base;
  EXPECT_THROW(replay_journal(std::string("not a journal at all, just text"), "j", mesh), IoError);
  std::string bad_header = r.bytes;
  bad_header[20] ^= 1;  // inside the header, under its checksum
  EXPECT_THROW(replay_journal(bad_header, "j", mesh), IoError);
  std::string new_version = r.bytes;
  new_version[8] = 3;  // a version from a later build
  try {
    replay_journal(new_version, "j", mesh);
    ADD_FAILURE() << "a version 3 journal was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("version 3"), std::string::npos) << e.what();
    EXPECT_EQ(e.where().byte_offset, 12u);
  }
  Mesh other = r.base;
  other.positions[0].x() += 1e-6f;
  EXPECT_THROW(replay_journal(r.bytes, "j", other), IoError);
  EXPECT_TRUE(identical(mesh, r.base));
}

TEST(Journal, TopologyChangesReplay) {
  scanpaint::test::TempDir dir;
  Mesh mesh = scanpaint::test::tetrahedron();
  mesh.ensure_colors({1, 2, 3, 4});
  const Mesh base = mesh;
  {
    JournalWriter journal(dir / "j", JournalBase::of(1, base), test::unsynced_journal_options());
    mesh.positions.push_back({0.5f, 0.5f, 0.5f});
    mesh.colors.push_back({9, 9, 9, 9});
    mesh.triangles.push_back({{0, 1, 4}});
    mesh.triangles[0] = {{2, 1, 0}};
    paint::ChangeSet changes;
    changes.topology = true;
    journal.append(mesh, changes);
    paint::ChangeSet colour;
    colour.vertices = {4, 0};
    mesh.colors[4] = {7, 7, 7, 7};
    mesh.colors[0] = {8, 8, 8, 8};
    journal.append(mesh, colour);
  }
  Mesh replayed = base;
  const JournalReplay replay = replay_journal(test::read_bytes(dir / "j"), "j", replayed);
  EXPECT_TRUE(replay.clean()) << replay.problem;
  EXPECT_EQ(replay.change_records, 2u);
  EXPECT_TRUE(identical(replayed, mesh));
}

TEST(Journal, ResumeAfterRecoveryContinuesTheSameJournal) {
  scanpaint::test::TempDir dir;
  Recorded r = record_session(dir / "j");
  // A torn tail, as a crash mid-write leaves it.
  test::write_bytes(dir / "j", r.bytes + std::string("\x30\x00\x00\x00\x01partial", 12));
  Mesh mesh = r.base;
  const JournalReplay replay = replay_journal(test::read_bytes(dir / "j"), "j", mesh);
  ASSERT_FALSE(replay.clean());
  EXPECT_EQ(replay.dropped_bytes, 12u);
  {
    auto journal = JournalWriter::resume(dir / "j", replay.good_bytes, mesh, test::unsynced_journal_options());
    paint::Canvas canvas(mesh, brush(0.2f, {1, 1, 250, 255}));
    for (int i = 30; i < 34; ++i) journal->append(mesh, canvas.paint(pose(i)));
  }
  Mesh again = r.base;
  const JournalReplay second = replay_journal(test::read_bytes(dir / "j"), "j", again);
  EXPECT_TRUE(second.clean()) << second.problem;
  EXPECT_TRUE(identical(again, mesh));
}

TEST(Journal, FailedWriteLeavesTheJournalEndingAtItsLastCompleteRecord) {
  scanpaint::test::TempDir dir;
  const auto path = dir / "j";
  const int status = test::in_child([&] {
    Mesh mesh = scanpaint::test::icosphere(3);
    JournalWriter journal(path, JournalBase::of(1, mesh), test::unsynced_journal_options());
    paint::Canvas canvas(mesh, brush(0.4f, {0, 0, 0, 255}));
    journal.sync_arrays(mesh);  // colours and normals: ~10 KiB
    const auto size = journal.stats().bytes;
    test::FileSizeLimit limit(size + 3000);
    int failures = 0;
    for (int i = 0; i < 40; ++i) {
      try {
        journal.append(mesh, canvas.paint(pose(i)));
      } catch (const IoError& e) {
        if (std::string(e.what()).find("journal write failed") == std::string::npos) return 3;
        ++failures;
      }
    }
    return failures > 0 ? 0 : 2;
  });
  ASSERT_EQ(status, 0) << "2: the size limit was never hit; 3: wrong message";
  const std::string bytes = test::read_bytes(path);
  Mesh mesh = scanpaint::test::icosphere(3);
  const JournalReplay replay = replay_journal(bytes, "j", mesh);
  EXPECT_TRUE(replay.clean()) << replay.problem;  // no partial record was left behind
  EXPECT_GT(replay.change_records, 1u);
}

TEST(Journal, FlusherSyncsWhatWasWritten) {
  scanpaint::test::TempDir dir;
  Mesh mesh = scanpaint::test::icosphere(2);
  JournalOptions options;
  options.sync_interval = std::chrono::milliseconds(5);
  JournalWriter journal(dir / "j", JournalBase::of(1, mesh), options);
  paint::Canvas canvas(mesh, brush(0.3f, {0, 0, 0, 255}));
  journal.append(mesh, canvas.paint(pose(0)));
  // Wait (bounded) for the flusher to pick it up; the count, not the time, is what is checked.
  for (int i = 0; i < 400 && journal.stats().syncs == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_GE(journal.stats().syncs, 1u);
  EXPECT_GE(journal.stats().records, 2u);
  journal.sync();
  EXPECT_GE(journal.stats().syncs, 2u);
}

TEST(Journal, ScanCountsWithoutApplying) {
  scanpaint::test::TempDir dir;
  const Recorded r = record_session(dir / "j");
  const JournalReplay scan = scan_journal(r.bytes, "j");
  Mesh mesh = r.base;
  const JournalReplay replay = replay_journal(r.bytes, "j", mesh);
  EXPECT_EQ(scan.records, replay.records);
  EXPECT_EQ(scan.change_records, replay.change_records);
  EXPECT_EQ(scan.good_bytes, replay.good_bytes);
  EXPECT_GT(scan.last_change_unix_ns, scan.header.created_unix_ns - 1);
}

}  // namespace
}  // namespace scanpaint::session
