// The journal and project fuzz targets rewrite checksums (fuzz/checksums.h) so that mutated inputs reach the
// decoders behind the CRCs. These tests hold the repair to that: it leaves intact files as they are, and a
// file with a changed payload byte, refused for its checksum before the repair, is no longer refused for
// its checksum after it.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "core/errors.h"
#include "fuzz/checksums.h"
#include "fuzz/session_mesh.h"
#include "session/journal.h"
#include "session/project.h"

namespace scanpaint::session {
namespace {

std::string corpus_file(const std::string& target, const std::string& name) {
  const auto path = std::filesystem::path(SCANPAINT_SOURCE_DIR) / "fuzz" / "corpus" / target / name;
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

JournalReplay replay(const std::string& bytes) {
  Mesh mesh = fuzz::journal_fuzz_mesh();
  return replay_journal(bytes, "seed.journal", mesh, ReplayOptions{false});
}

TEST(FuzzChecksums, IntactJournalsAndProjectsAreLeftAsTheyAre) {
  for (const char* name : {"strokes.journal", "topology.journal"}) {
    const std::string seed = corpus_file("journal", name);
    ASSERT_GT(seed.size(), kJournalHeaderBytes) << name;
    ASSERT_TRUE(replay(seed).clean()) << name;
    EXPECT_EQ(fuzz::with_journal_checksums(seed), seed) << name;
  }
  for (const char* name : {"bare.scanpaint", "full.scanpaint"}) {
    const std::string seed = corpus_file("project", name);
    ASSERT_NO_THROW(decode_project(seed, name));
    EXPECT_EQ(fuzz::with_project_checksums(seed), seed) << name;
  }
}

TEST(FuzzChecksums, AChangedJournalRecordGetsPastItsChecksum) {
  const std::string seed = corpus_file("journal", "strokes.journal");
  const JournalReplay intact = replay(seed);
  ASSERT_GE(intact.records, 3u);
  // The second record's type byte: change it to a type no record has.
  std::uint32_t first_length;
  std::memcpy(&first_length, seed.data() + kJournalHeaderBytes, 4);
  const std::size_t second = kJournalHeaderBytes + 9 + first_length;
  ASSERT_LT(second + 4, seed.size());
  std::string changed = seed;
  changed[second + 4] = static_cast<char>(0xee);

  const JournalReplay before = replay(changed);
  EXPECT_NE(before.problem.find("fails its checksum"), std::string::npos) << before.problem;
  EXPECT_EQ(before.records, 1u);

  const std::string repaired = fuzz::with_journal_checksums(changed);
  EXPECT_EQ(repaired.size(), changed.size());
  const JournalReplay after = replay(repaired);
  EXPECT_FALSE(after.clean());
  EXPECT_EQ(after.problem.find("checksum"), std::string::npos) << after.problem;  // the decoder refused it
  EXPECT_EQ(after.records, 1u);
}

TEST(FuzzChecksums, AChangedProjectChunkGetsPastItsChecksum) {
  const std::string seed = corpus_file("project", "full.scanpaint");
  // The first chunk's payload starts after the 16-byte file header and the chunk's tag and length.
  std::string changed = seed;
  changed[16 + 12] = '\x01';  // META is JSON: a control character where '{' was
  try {
    decode_project(changed, "changed.scanpaint");
    ADD_FAILURE() << "a changed chunk was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("fails its checksum"), std::string::npos) << e.what();
  }
  const std::string repaired = fuzz::with_project_checksums(changed);
  try {
    decode_project(repaired, "repaired.scanpaint");
    ADD_FAILURE() << "a META chunk that is not JSON was accepted";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace scanpaint::session
