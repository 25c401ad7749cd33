// libFuzzer target: REG.json. A parsed record is a finite similarity and survives registration_to_json →
// parse_registration_json.

#include <cmath>

#include "core/errors.h"
#include "fuzz/fuzz_support.h"
#include "registration/registration_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scanpaint;
  registration::RegistrationRecord record;
  try {
    record = registration::parse_registration_json(fuzz::as_text(data, size), "REG.json");
  } catch (const IoError&) {
    return 0;
  }
  const Similarity& s = record.mesh_from_tracker;
  FUZZ_EXPECT(std::isfinite(s.scale) && s.scale > 0 && s.rotation.coeffs().allFinite() && s.translation.allFinite());
  registration::RegistrationRecord again;
  try {
    again = registration::parse_registration_json(registration::registration_to_json(record), "round-trip.json");
  } catch (const IoError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("registration_to_json output does not parse");
  }
  FUZZ_EXPECT(again.method == record.method && again.iterations == record.iterations &&
              again.converged == record.converged && again.warnings == record.warnings);
  FUZZ_EXPECT((again.mesh_from_tracker.matrix() - s.matrix()).cwiseAbs().maxCoeff() <= 1e-9 * (1 + s.matrix().cwiseAbs().maxCoeff()));
  return 0;
}
