#include "paint/filter.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint::paint {

void validate_filter(const Filter& filter) {
  if (!(filter.alpha >= 0.0f && filter.alpha <= 1.0f))
    throw InvalidInput("filter alpha must be in [0, 1], got " + std::to_string(filter.alpha));
}

float filter_alpha(const Filter& filter, float tip_distance, float reach) {
  switch (filter.kind) {
    case FilterKind::over:
      return 1.0f;
    case FilterKind::blend:
      return filter.alpha;
    case FilterKind::distance: {
      const float t = reach > 0.0f ? std::clamp(tip_distance / reach, 0.0f, 1.0f) : 0.0f;
      switch (filter.falloff) {
        case Falloff::linear:
          return filter.alpha * (1.0f - t);
        case Falloff::smooth:
          return filter.alpha * (1.0f - t * t * (3.0f - 2.0f * t));
        case Falloff::proportional:
          return filter.alpha * t;
      }
      return filter.alpha;
    }
  }
  return 1.0f;
}

std::uint8_t composite_byte(std::uint8_t start, std::uint8_t target, float alpha) {
  const float s = start;
  const float value = s + alpha * (static_cast<float>(target) - s);
  // Values stay within [0, 255] for alpha in [0, 1]; the clamp guards the rounding at the ends.
  return static_cast<std::uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));
}

Rgba8 composite(Rgba8 start, Rgba8 paint, float alpha) {
  return {composite_byte(start.r, paint.r, alpha), composite_byte(start.g, paint.g, alpha),
          composite_byte(start.b, paint.b, alpha), composite_byte(start.a, 255, alpha)};
}

std::uint8_t luminance(Rgba8 paint) {
  const unsigned y = 299u * paint.r + 587u * paint.g + 114u * paint.b;
  return static_cast<std::uint8_t>((y + 500u) / 1000u);
}

}  // namespace scanpaint::paint
