#pragma once
// Shared by the libFuzzer targets and by their corpus replay in the normal build.
//
// Each target feeds bytes to one parser. A parser may accept the input or refuse it with the exception its
// header promises (IoError for files, ResourceLimit for sizes beyond the machine, nullopt for device data).
// Anything else — another exception, a result that breaks the parser's own promises, a sanitizer report —
// is a finding: fuzz_fail() aborts so libFuzzer keeps the input.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string_view>

namespace scanpaint::fuzz {

[[noreturn]] inline void fuzz_fail(const char* what) {
  std::fprintf(stderr, "fuzz target invariant broken: %s\n", what);
  std::abort();
}

inline std::span<const char> as_chars(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace scanpaint::fuzz

#define FUZZ_EXPECT(cond)                                    \
  do {                                                       \
    if (!(cond)) ::scanpaint::fuzz::fuzz_fail(#cond);        \
  } while (0)
