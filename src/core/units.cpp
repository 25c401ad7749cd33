#include "core/units.h"

#include "core/errors.h"

namespace scanpaint {

std::optional<double> metres_per_unit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::m: return 1.0;
    case LengthUnit::cm: return 0.01;
    case LengthUnit::mm: return 0.001;
    case LengthUnit::in: return 0.0254;
    case LengthUnit::unknown: return std::nullopt;
  }
  return std::nullopt;
}

LengthUnit parse_length_unit(std::string_view text) {
  if (text == "m" || text == "metre" || text == "meter" || text == "metres" || text == "meters") return LengthUnit::m;
  if (text == "cm") return LengthUnit::cm;
  if (text == "mm") return LengthUnit::mm;
  if (text == "in" || text == "inch" || text == "inches") return LengthUnit::in;
  if (text == "unknown" || text.empty()) return LengthUnit::unknown;
  throw InvalidInput("unknown length unit '" + std::string(text) + "' (expected in, cm, mm or m)");
}

std::string_view to_string(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::m: return "m";
    case LengthUnit::cm: return "cm";
    case LengthUnit::mm: return "mm";
    case LengthUnit::in: return "in";
    case LengthUnit::unknown: return "unknown";
  }
  return "unknown";
}

}  // namespace scanpaint
