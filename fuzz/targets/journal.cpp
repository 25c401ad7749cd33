// libFuzzer target: journal recovery. Whatever the bytes, replay either refuses the header (IoError) or
// applies a prefix of good records and stops at the first bad one; the mesh stays valid, replay is
// deterministic, cutting the journal at good_bytes replays to the same mesh with nothing dropped, and the
// undo history rebuilt on the way undoes and redoes cleanly.
// Each input is checked as it is and again with its checksums rewritten (fuzz/checksums.h), so that
// mutated records get past their CRCs into the record decoders.

#include "session/journal.h"

#include <string>

#include "core/errors.h"
#include "fuzz/checksums.h"
#include "fuzz/fuzz_support.h"
#include "fuzz/mesh_target.h"
#include "fuzz/session_mesh.h"
#include "paint/undo.h"

namespace {

void check_journal(std::span<const char> bytes) {
  using namespace scanpaint;
  using namespace scanpaint::session;
  static const Mesh base = fuzz::journal_fuzz_mesh();
  Mesh mesh = base;
  JournalReplay replay;
  try {
    // The seeds were written for this mesh, but a base check would hide everything behind a 64-bit hash.
    replay = replay_journal(bytes, "fuzz.journal", mesh, ReplayOptions{false});
  } catch (const IoError&) {
    FUZZ_EXPECT(fuzz::same_mesh(mesh, base));  // a refused header changes nothing
    return;
  }
  try {
    mesh.validate();
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("replay left an invalid mesh");
  }
  FUZZ_EXPECT(replay.good_bytes + replay.dropped_bytes == bytes.size());
  FUZZ_EXPECT(replay.clean() == (replay.dropped_bytes == 0));
  FUZZ_EXPECT(replay.change_records + replay.groups + replay.settings_records == replay.records);

  const JournalReplay scan = scan_journal(bytes, "fuzz.journal");
  FUZZ_EXPECT(scan.good_bytes >= replay.good_bytes && scan.records >= replay.records);

  // Replay again, cut at good_bytes and rebuilding the undo history: the same mesh, and every rebuilt step
  // undoes and redoes cleanly (each leaves a valid mesh), back to where the history starts and forward to the
  // replayed mesh again.
  Mesh again = base;
  paint::UndoHistory history(std::size_t{16} << 20);
  ReplayOptions with_history{false};
  with_history.history = &history;
  const JournalReplay second = replay_journal(bytes.first(replay.good_bytes), "fuzz.journal", again, with_history);
  FUZZ_EXPECT(second.clean() && second.records == replay.records);
  FUZZ_EXPECT(fuzz::same_mesh(mesh, again));
  std::size_t undone = 0;
  try {
    while (history.can_undo()) {
      history.undo(again);
      again.validate();
      ++undone;
    }
    for (; undone > 0; --undone) {
      history.redo(again);
      again.validate();
    }
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("a rebuilt undo step does not fit the mesh");
  }
  FUZZ_EXPECT(fuzz::same_mesh(mesh, again));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = scanpaint::fuzz::as_chars(data, size);
  check_journal(bytes);
  const std::string repaired = scanpaint::fuzz::with_journal_checksums(std::string(bytes.data(), bytes.size()));
  if (repaired != std::string_view(bytes.data(), bytes.size())) check_journal(repaired);
  return 0;
}
