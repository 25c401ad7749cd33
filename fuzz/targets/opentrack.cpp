// libFuzzer target: OpenTrack UDP datagrams. A decoded packet has six finite values and gives a finite,
// unit-quaternion sample; anything else must be refused (nullopt), never crash.

#include <cmath>

#include "fuzz/fuzz_support.h"
#include "tracking/opentrack_source.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scanpaint::tracking;
  const auto values = decode_opentrack_packet(scanpaint::fuzz::as_text(data, size));
  if (!values) return 0;
  FUZZ_EXPECT(size == kOpenTrackPacketBytes);
  for (double v : *values) FUZZ_EXPECT(std::isfinite(v));
  const PoseSample sample = sample_from_opentrack(*values, 1, false);
  FUZZ_EXPECT(sample.position.allFinite());
  FUZZ_EXPECT(sample.orientation.coeffs().allFinite());
  FUZZ_EXPECT(std::abs(sample.orientation.norm() - 1.0) < 1e-6);
  const auto again = encode_opentrack_packet(*values);
  FUZZ_EXPECT(std::string_view(again.data(), again.size()) == scanpaint::fuzz::as_text(data, size) ||
              // -0.0 and +0.0, or NaN payloads, can differ in bits while decoding to equal values
              decode_opentrack_packet(std::string_view(again.data(), again.size())) == values);
  return 0;
}
