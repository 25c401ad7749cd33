// libFuzzer target: journal recovery. Whatever the bytes, replay either refuses the header (IoError) or
// applies a prefix of good records and stops at the first bad one; the mesh stays valid, replay is
// deterministic, and cutting the journal at good_bytes replays to the same mesh with nothing dropped.
// Each input is checked as it is and again with its checksums rewritten (fuzz/checksums.h), so that
// mutated records get past their CRCs into the record decoders.

#include "session/journal.h"

#include <string>

#include "core/errors.h"
#include "fuzz/checksums.h"
#include "fuzz/fuzz_support.h"
#include "fuzz/mesh_target.h"
#include "fuzz/session_mesh.h"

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

  Mesh again = base;
  const JournalReplay second =
      replay_journal(bytes.first(replay.good_bytes), "fuzz.journal", again, ReplayOptions{false});
  FUZZ_EXPECT(second.clean() && second.records == replay.records);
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
