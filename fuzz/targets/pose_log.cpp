// libFuzzer target: POSES.csv. Parsed samples keep the header's promises (finite, unit quaternion, times
// never decreasing, station 1..64) and survive format_pose_log → parse_pose_log unchanged.

#include <cmath>

#include "core/errors.h"
#include "fuzz/fuzz_support.h"
#include "tracking/pose_log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scanpaint;
  using namespace scanpaint::tracking;
  std::vector<PoseSample> samples;
  try {
    samples = parse_pose_log(fuzz::as_text(data, size), "POSES.csv");
  } catch (const IoError&) {
    return 0;
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const PoseSample& s = samples[i];
    FUZZ_EXPECT(std::isfinite(s.t_s) && s.position.allFinite() && s.orientation.coeffs().allFinite());
    FUZZ_EXPECT(std::abs(s.orientation.norm() - 1.0) < 1e-9);
    FUZZ_EXPECT(s.station >= 1 && s.station <= 64);
    if (i > 0) FUZZ_EXPECT(s.t_s >= samples[i - 1].t_s);
  }
  const std::string text = format_pose_log(samples);
  std::vector<PoseSample> again;
  try {
    again = parse_pose_log(text, "round-trip.csv");
  } catch (const IoError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::fuzz_fail("format_pose_log output does not parse");
  }
  FUZZ_EXPECT(again.size() == samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    FUZZ_EXPECT(again[i].t_s == samples[i].t_s && again[i].position == samples[i].position);
    FUZZ_EXPECT(again[i].pressed == samples[i].pressed && again[i].station == samples[i].station);
    FUZZ_EXPECT((again[i].orientation.coeffs() - samples[i].orientation.coeffs()).norm() < 1e-12);
  }
  return 0;
}
