// libFuzzer target: read_ply (see fuzz/mesh_target.h for what counts as a finding).
#include "fuzz/mesh_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return scanpaint::fuzz::fuzz_mesh_reader(&scanpaint::io::read_ply, data, size);
}
