// libFuzzer target: BRUSH.json. A parsed brush is valid (validate_brush) and survives brush_to_json →
// parse_brush_json with the same settings.

#include "core/errors.h"
#include "fuzz/fuzz_support.h"
#include "paint/brush_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scanpaint;
  using namespace scanpaint::paint;
  Brush brush;
  try {
    brush = parse_brush_json(fuzz::as_text(data, size), "BRUSH.json", 1.0f);
  } catch (const IoError&) {
    return 0;
  }
  try {
    validate_brush(brush);
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("parse_brush_json returned an invalid brush");
  }
  std::string text;
  try {
    text = brush_to_json(brush);
  } catch (const InvalidInput&) {
    return 0;  // settings the file format cannot hold yet (documented)
  }
  Brush again;
  try {
    again = parse_brush_json(text, "round-trip.json", 1.0f);
  } catch (const IoError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("brush_to_json output does not parse");
  }
  FUZZ_EXPECT(brush_to_json(again) == text);
  return 0;
}
