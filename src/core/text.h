#pragma once
// Small text helpers that the line-based readers and the messages share.

#include <cctype>
#include <sstream>
#include <string>
#include <string_view>

namespace scanpaint {

//! s without leading and trailing white space (spaces, tabs, CR, LF, VT, FF).
inline std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

//! x with `digits` significant digits, for messages ("0.123", "1.5e+03").
inline std::string format_number(double x, int digits = 3) {
  std::ostringstream out;
  out.precision(digits);
  out << x;
  return out.str();
}

}  // namespace scanpaint
