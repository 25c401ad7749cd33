#pragma once
// Length units. Meshes carry the units of their file (often unknown); the tracker reports in its own.

#include <numbers>
#include <optional>
#include <string>
#include <string_view>

namespace scanpaint {

enum class LengthUnit { unknown, m, cm, mm, in };

//! Metres per unit; nullopt for LengthUnit::unknown.
std::optional<double> metres_per_unit(LengthUnit unit);
//! Parses "m", "cm", "mm", "in" (also "inch", "inches", "metre", "meter"); throws InvalidInput otherwise.
LengthUnit parse_length_unit(std::string_view text);
std::string_view to_string(LengthUnit unit);

//! Angles are given in degrees in files and options, and used in radians.
inline constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;

}  // namespace scanpaint
