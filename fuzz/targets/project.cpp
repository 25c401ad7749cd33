// libFuzzer target: the project container. decode_project refuses malformed bytes with IoError (or
// ResourceLimit) and nothing else; a project it accepts has a valid mesh, and encoding it is a fixed point
// (encode(decode(encode(p))) == encode(p)).

#include "core/errors.h"
#include "fuzz/fuzz_support.h"
#include "session/project.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scanpaint;
  using namespace scanpaint::session;
  Project project;
  try {
    project = decode_project(fuzz::as_chars(data, size), "fuzz.scanpaint");
  } catch (const IoError&) {
    return 0;
  } catch (const ResourceLimit&) {
    return 0;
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
  return 0;
}
