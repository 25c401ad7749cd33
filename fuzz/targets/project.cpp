// libFuzzer target: the project container. decode_project refuses malformed bytes with IoError (or
// ResourceLimit) and nothing else; a project it accepts has a valid mesh, and encoding it is a fixed point
// (encode(decode(encode(p))) == encode(p)). Each input is checked as it is and again with its chunk
// checksums rewritten (fuzz/checksums.h), so that mutated chunks reach the META and MESH decoders.

#include "session/project.h"

#include <string>

#include "core/errors.h"
#include "fuzz/checksums.h"
#include "fuzz/fuzz_support.h"

namespace {

void check_project(std::span<const char> bytes) {
  using namespace scanpaint;
  using namespace scanpaint::session;
  Project project;
  try {
    project = decode_project(bytes, "fuzz.scanpaint");
  } catch (const IoError&) {
    return;
  } catch (const ResourceLimit&) {
    return;
  }
  try {
    project.mesh.validate();
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("decode_project returned an invalid mesh");
  }
  std::string once;
  try {
    once = encode_project(project);
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("a decoded project cannot be encoded");
  }
  Project again;
  try {
    again = decode_project(once, "round-trip.scanpaint");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("an encoded project does not decode");
  }
  FUZZ_EXPECT(encode_project(again) == once);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = scanpaint::fuzz::as_chars(data, size);
  check_project(bytes);
  const std::string repaired = scanpaint::fuzz::with_project_checksums(std::string(bytes.data(), bytes.size()));
  if (repaired != std::string_view(bytes.data(), bytes.size())) check_project(repaired);
  return 0;
}
