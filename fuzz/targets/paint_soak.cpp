// libFuzzer target: structured fuzzing of edit sequences. The input bytes drive the paint soak's step
// interpreter (fuzz/paint_soak.h): which mesh, which brushes (every shape, fill, occlusion, glue, filter,
// texture, refine, displacement), where each sample goes, when strokes end, undo, redo, crash-and-recover and
// save. Every invariant of the soak is checked after every step; a broken one aborts with its step and what
// broke, so libFuzzer keeps the input.

#include <unistd.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "fuzz/fuzz_support.h"
#include "fuzz/paint_soak.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  static const fs::path dir = fs::temp_directory_path() / ("scanpaint-paint-soak-" + std::to_string(getpid()));
  std::error_code ignored;
  fs::remove_all(dir, ignored);
  scanpaint::soak::SoakInput input(std::span<const std::uint8_t>(data, size));
  scanpaint::soak::SoakOptions options;
  options.dir = dir;
  options.max_steps = 48;  // each input is a short session; libFuzzer explores many
  options.vertex_cap = 1500;
  options.queries = 6;
  options.texturing = scanpaint::soak::SoakOptions::Texturing::by_input;
  try {
    scanpaint::soak::PaintSoak soak(input, options);
    soak.run();
  } catch (const scanpaint::soak::SoakFailure& e) {
    std::fprintf(stderr, "%s\n", e.what());
    scanpaint::fuzz::fuzz_fail("a paint soak invariant broke");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    scanpaint::fuzz::fuzz_fail("the paint engine threw during a valid session");
  }
  fs::remove_all(dir, ignored);
  return 0;
}
