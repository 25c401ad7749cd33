#pragma once
// CLI11 validators for what its own ones let through: CLI::Range and CLI::PositiveNumber pass NaN (every
// comparison with it is false), a float option takes 1e300 as infinity, and an unsigned option takes a
// value beyond 64 bits as the largest one. Each returns a message that CLI11 prefixes with the option name.

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <system_error>

namespace scanpaint::cli {

//! A finite number of type T (float or double): refuses nan, inf and values beyond T's range. Text that is
//! not a number at all is left to CLI11's conversion, which says so.
template <typename T>
CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const char* first = text.data();
        const char* last = text.data() + text.size();
        if (first != last && *first == '+') ++first;
        T value{};
        const auto [ptr, ec] = std::from_chars(first, last, value);
        if (ec == std::errc::result_out_of_range && ptr == last) return "'" + text + "' is beyond the range of a number";
        if (ec != std::errc() || ptr != last) return {};
        if (!std::isfinite(value)) return "'" + text + "' is not a finite number";
        return {};
      },
      "FINITE", "finite");
}

//! A finite number above 0 (positive) or at or above 0 (non-negative), with a message that says so; CLI11's
//! PositiveNumber prints its range as [2.22507e-308 - 1.79769e+308] and lets NaN through.
inline CLI::Validator positive_number(bool allow_zero = false) {
  return CLI::Validator(
      [allow_zero](std::string& text) -> std::string {
        std::string finite = finite_number<double>()(text);
        if (!finite.empty()) return finite;
        const char* first = text.data();
        const char* last = text.data() + text.size();
        if (first != last && *first == '+') ++first;
        double value = 0;
        const auto [ptr, ec] = std::from_chars(first, last, value);
        if (ec != std::errc() || ptr != last) return {};  // not a number: CLI11's conversion says so
        if (allow_zero ? value >= 0 : value > 0) return {};
        return "'" + text + "' must be " + (allow_zero ? "0 or more" : "more than 0");
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE", allow_zero ? "non-negative" : "positive");
}
inline CLI::Validator non_negative_number() { return positive_number(true); }

//! A decimal integer from 0 to 2^64 - 1: refuses a sign and anything larger.
inline CLI::Validator unsigned_64() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (ec == std::errc::result_out_of_range) return "'" + text + "' is beyond 64 bits (0 to 18446744073709551615)";
        if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
          return "'" + text + "' is not a whole number from 0 to 18446744073709551615";
        return {};
      },
      "UINT64", "unsigned 64-bit");
}

}  // namespace scanpaint::cli
