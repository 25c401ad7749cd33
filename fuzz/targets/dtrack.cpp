// libFuzzer target: ART DTrack UDP datagrams (dtrack::decode_frame) and the samples a frame gives
// (samples_from_dtrack_frame). The input is one datagram. Findings: a crash, an exception (the decoder
// promises none), a refusal without a message, an accepted frame that breaks the decoder's promises (finite
// values, Flysticks in id order, counts and controllers within their limits, button bits within the
// buttons), samples that are not finite or not unit quaternions, force outside 0..1, or a frame that does
// not survive encode -> decode to the printed precision.

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "fuzz/fuzz_support.h"
#include "tracking/dtrack_protocol.h"
#include "tracking/dtrack_source.h"

namespace dt = scanpaint::tracking::dtrack;
using scanpaint::tracking::DTrackConfig;
using scanpaint::tracking::DTrackStylusKind;

namespace {

// What 3 printed decimals keep of a value (and the double's own spacing for large ones).
bool close(double a, double b, double decimals_tolerance) {
  return std::abs(a - b) <= decimals_tolerance + 4 * std::numeric_limits<double>::epsilon() * std::max(std::abs(a), std::abs(b));
}

void check_frame(const dt::Frame& f) {
  if (f.time_of_day_s) FUZZ_EXPECT(*f.time_of_day_s >= 0 && *f.time_of_day_s < dt::kSecondsPerDay + 1);
  if (f.epoch_us) FUZZ_EXPECT(*f.epoch_us < 1000000);
  for (const auto& b : f.bodies) {
    FUZZ_EXPECT(b.id >= 0);
    FUZZ_EXPECT(std::isfinite(b.quality));
    FUZZ_EXPECT(b.position_mm.allFinite() && b.rotation.allFinite());
  }
  FUZZ_EXPECT(f.flysticks.empty() || f.flystick_format);
  for (std::size_t i = 0; i < f.flysticks.size(); ++i) {
    const dt::Flystick& s = f.flysticks[i];
    FUZZ_EXPECT(s.id == static_cast<int>(i));
    FUZZ_EXPECT(std::isfinite(s.quality) && s.position_mm.allFinite() && s.rotation.allFinite());
    FUZZ_EXPECT(s.button_count >= 0 && s.button_count <= dt::kMaxFlystickButtons);
    FUZZ_EXPECT(s.controllers.size() <= static_cast<std::size_t>(dt::kMaxFlystickControllers));
    for (double c : s.controllers) FUZZ_EXPECT(c >= -1.0 && c <= 1.0);
    if (*f.flystick_format == dt::FlystickFormat::new_6df2) {
      FUZZ_EXPECT((s.buttons >> s.button_count) == 0);
    } else {
      FUZZ_EXPECT(s.button_count == dt::kOldFlystickButtons && s.controllers.size() == 2);
    }
  }
}

void check_samples(const dt::Frame& f, const DTrackConfig& config) {
  const auto out = scanpaint::tracking::samples_from_dtrack_frame(f, config);
  for (const auto* s : {&out.stylus, &out.object}) {
    if (!*s) continue;
    FUZZ_EXPECT((*s)->position.allFinite());
    FUZZ_EXPECT((*s)->orientation.coeffs().allFinite());
    FUZZ_EXPECT(std::abs((*s)->orientation.norm() - 1.0) < 1e-9);
    FUZZ_EXPECT((*s)->force >= 0.0f && (*s)->force <= 1.0f);
  }
  if (out.stylus) FUZZ_EXPECT(out.stylus->station == scanpaint::tracking::kDTrackStylusStation);
  if (out.object) FUZZ_EXPECT(out.object->station == scanpaint::tracking::kDTrackObjectStation);
}

void check_round_trip(const dt::Frame& f) {
  std::string text;
  try {
    text = dt::encode_frame(f);
  } catch (const scanpaint::InvalidInput&) {
    return;  // a value too large to print with its decimals in 64 characters: the encoder says so
  }
  const dt::DecodeResult again = dt::decode_frame(text);
  FUZZ_EXPECT(again.ok());
  const dt::Frame& g = *again.frame;
  FUZZ_EXPECT(g.frame == f.frame);
  FUZZ_EXPECT(g.time_of_day_s.has_value() == f.time_of_day_s.has_value());
  if (f.time_of_day_s) FUZZ_EXPECT(close(*g.time_of_day_s, *f.time_of_day_s, 5e-7));
  FUZZ_EXPECT(g.bodies.size() == f.bodies.size());
  for (std::size_t i = 0; i < f.bodies.size(); ++i) {
    FUZZ_EXPECT(g.bodies[i].id == f.bodies[i].id);
    FUZZ_EXPECT(close(g.bodies[i].quality, f.bodies[i].quality, 5e-4));
    for (int k = 0; k < 3; ++k) FUZZ_EXPECT(close(g.bodies[i].position_mm[k], f.bodies[i].position_mm[k], 5e-4));
    for (int k = 0; k < 9; ++k) FUZZ_EXPECT(close(g.bodies[i].rotation(k % 3, k / 3), f.bodies[i].rotation(k % 3, k / 3), 5e-7));
  }
  FUZZ_EXPECT(g.flysticks.size() == f.flysticks.size());
  FUZZ_EXPECT(g.flystick_format == f.flystick_format);
  for (std::size_t i = 0; i < f.flysticks.size(); ++i) {
    FUZZ_EXPECT(g.flysticks[i].buttons == f.flysticks[i].buttons);
    FUZZ_EXPECT(g.flysticks[i].button_count == f.flysticks[i].button_count);
    FUZZ_EXPECT(g.flysticks[i].controllers.size() == f.flysticks[i].controllers.size());
    for (std::size_t c = 0; c < f.flysticks[i].controllers.size(); ++c) {
      FUZZ_EXPECT(close(g.flysticks[i].controllers[c], f.flysticks[i].controllers[c], 5e-4));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const dt::DecodeResult r = dt::decode_frame(scanpaint::fuzz::as_text(data, size));
  if (!r.ok()) {
    FUZZ_EXPECT(!r.error.message.empty());
    return 0;
  }
  check_frame(*r.frame);
  DTrackConfig body;
  body.object_body_id = 1;
  check_samples(*r.frame, body);
  DTrackConfig stick;
  stick.stylus_kind = DTrackStylusKind::flystick;
  stick.paint_button = 1;
  stick.force_controller = 1;
  stick.object_body_id = 0;
  check_samples(*r.frame, stick);
  check_round_trip(*r.frame);
  return 0;
}
