#pragma once
// Helpers shared by the text formats (OBJ, OFF, ASCII STL): a line-counting scanner that parses numbers in
// place with std::from_chars (no copies, no locale), and a buffered writer that formats with std::to_chars.
// Internal to io/; not part of the library interface.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "core/errors.h"
#include "core/mesh.h"
#include "core/progress.h"
#include "io/byte_sink.h"

namespace scanpaint::io::text_io {

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
inline bool is_space(char c) { return is_blank(c) || c == '\n'; }

//! A short, printable rendering of a token for error messages.
inline std::string quote(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (char c : token.substr(0, kMax)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (token.size() > kMax) out += "...";
  out += "'";
  return out;
}

enum class NumberStatus { ok, malformed, non_finite, out_of_range };

//! Parses the whole token as a float (correctly rounded, so shortest to_chars output round-trips).
//! A leading '+' is accepted; values too small for a float become (signed) zero or a subnormal.
inline NumberStatus parse_float(std::string_view token, float& value) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') {
    ++first;
    if (first != last && *first == '-') return NumberStatus::malformed;
  }
  auto [ptr, ec] = std::from_chars(first, last, value);
  if (ptr != last) return NumberStatus::malformed;
  if (ec == std::errc::result_out_of_range) {
    // Underflow is harmless (the value is zero or subnormal in float); overflow is not a coordinate.
    long double wide = 0;
    auto [wide_ptr, wide_ec] = std::from_chars(first, last, wide);
    if (wide_ptr != last) return NumberStatus::malformed;
    if (wide_ec == std::errc() && std::fabs(wide) < 1.0L) {
      value = static_cast<float>(wide);
      return NumberStatus::ok;
    }
    // Below even long double's range: an exponent like e-5000 is zero, e+5000 is overflow.
    const bool negative_exponent = std::string_view(first, last).find("e-") != std::string_view::npos ||
                                   std::string_view(first, last).find("E-") != std::string_view::npos;
    if (wide_ec == std::errc::result_out_of_range && negative_exponent) {
      value = *first == '-' ? -0.0f : 0.0f;
      return NumberStatus::ok;
    }
    return NumberStatus::out_of_range;
  }
  if (ec != std::errc()) return NumberStatus::malformed;
  if (!std::isfinite(value)) return NumberStatus::non_finite;
  return NumberStatus::ok;
}

//! Parses the whole token as a decimal integer (optional sign).
template <class Int>
bool parse_integer(std::string_view token, Int& value) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') {
    ++first;
    if (first != last && *first == '-') return false;
  }
  auto [ptr, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && ptr == last;
}

//! Walks a text buffer line by line. Tokens are runs of non-blank characters on the current line; a
//! token starting with the comment character ends the line. With comment_ends_tokens, the comment
//! character also ends a token it appears inside (OFF: "0#red" is the number 0 and a comment).
class Scanner {
 public:
  Scanner(std::span<const char> bytes, const std::filesystem::path& name, char comment = '#',
          bool line_continuations = false, bool comment_ends_tokens = false)
      : begin_(bytes.data()),
        pos_(bytes.data()),
        end_(bytes.data() + bytes.size()),
        name_(name),
        comment_(comment),
        continuations_(line_continuations),
        comment_ends_tokens_(comment_ends_tokens) {}

  bool at_end() const { return pos_ == end_; }
  std::uint64_t line() const { return line_; }
  std::size_t offset() const { return static_cast<std::size_t>(pos_ - begin_); }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - pos_); }
  const char* position() const { return pos_; }
  const std::filesystem::path& name() const { return name_; }

  //! Skips blanks (not newlines), and backslash-newline pairs when continuations are enabled.
  void skip_blanks() {
    while (pos_ != end_) {
      const char c = *pos_;
      if (is_blank(c)) {
        ++pos_;
      } else if (continuations_ && c == '\\' && continues_line()) {
        skip_continuation();
      } else {
        break;
      }
    }
  }

  //! True at the end of the current line (after skipping blanks): newline, comment or end of data.
  bool at_line_end() {
    skip_blanks();
    return pos_ == end_ || *pos_ == '\n' || *pos_ == comment_;
  }

  //! Moves past the next newline (or to the end of data).
  void next_line() {
    if (pos_ != end_ && *pos_ == '\n') {  // the usual case: the line was parsed up to its end
      ++pos_;
      ++line_;
      return;
    }
    const void* newline = std::memchr(pos_, '\n', remaining());
    if (newline == nullptr) {
      pos_ = end_;
    } else {
      pos_ = static_cast<const char*>(newline) + 1;
      ++line_;
    }
  }

  //! Skips blank lines and comment lines, stopping at the first character of the next content line.
  //! Returns false at the end of data.
  bool skip_to_content() {
    for (;;) {
      skip_blanks();
      if (pos_ == end_) return false;
      if (*pos_ != '\n' && *pos_ != comment_) return true;
      next_line();
    }
  }

  //! The next token on the current line, empty at the line end.
  std::string_view token() {
    if (at_line_end()) return {};
    const char* start = pos_;
    while (pos_ != end_ && !is_space(*pos_) && !(comment_ends_tokens_ && *pos_ == comment_) &&
           !(continuations_ && *pos_ == '\\' && continues_line()))
      ++pos_;
    return {start, static_cast<std::size_t>(pos_ - start)};
  }

  //! The next token, which must exist; `what` names it in the error.
  std::string_view require_token(std::string_view what) {
    std::string_view t = token();
    if (t.empty()) fail(std::string(at_end() ? "unexpected end of file, expected " : "expected ") +
                        std::string(what));
    return t;
  }

  float parse_coordinate(std::string_view token) {
    float value = 0;
    switch (parse_float(token, value)) {
      case NumberStatus::ok:
        return value;
      case NumberStatus::non_finite:
        fail("non-finite coordinate " + quote(token));
      case NumberStatus::out_of_range:
        fail("coordinate " + quote(token) + " is beyond the float range");
      case NumberStatus::malformed:
        break;
    }
    fail("malformed number " + quote(token));
  }

  float require_coordinate(std::string_view what) { return parse_coordinate(require_token(what)); }

  [[noreturn]] void fail(const std::string& message) const { throw IoError(name_, message, {line_, {}}); }
  [[noreturn]] void fail_at_line(std::uint64_t line, const std::string& message) const {
    throw IoError(name_, message, {line, {}});
  }

  //! Calls report() about every 16 MiB so that progress costs nothing measurable.
  void report_progress(const Progress* progress, std::string_view stage) {
    if (progress == nullptr || offset() < next_report_) return;
    next_report_ = offset() + (std::size_t{1} << 24);
    const std::size_t total = static_cast<std::size_t>(end_ - begin_);
    report(progress, stage, total == 0 ? 1.0 : static_cast<double>(offset()) / static_cast<double>(total));
  }

 private:
  bool continues_line() const {
    const char* next = pos_ + 1;
    if (next != end_ && *next == '\r') ++next;
    return next != end_ && *next == '\n';
  }
  void skip_continuation() {
    pos_ += pos_[1] == '\r' ? 3 : 2;
    ++line_;
  }

  const char* begin_;
  const char* pos_;
  const char* end_;
  const std::filesystem::path& name_;
  char comment_;
  bool continuations_;
  bool comment_ends_tokens_;
  std::uint64_t line_ = 1;
  std::size_t next_report_ = 0;
};

//! Collects formatted text in a fixed buffer and hands it to the sink in large pieces (a virtual call per
//! number would dominate the writing time).
class TextWriter {
 public:
  explicit TextWriter(ByteSink& sink) : sink_(sink) {}
  TextWriter(const TextWriter&) = delete;
  TextWriter& operator=(const TextWriter&) = delete;
  ~TextWriter() = default;  // flush() is explicit: a destructor must not throw

  void text(std::string_view s) {
    if (s.size() > kCapacity - used_) flush();
    if (s.size() > kCapacity) {
      sink_.write(s.data(), s.size());
      return;
    }
    std::copy(s.begin(), s.end(), buffer_ + used_);
    used_ += s.size();
  }
  void character(char c) {
    if (used_ == kCapacity) flush();
    buffer_[used_++] = c;
  }
  //! Shortest text that parses back to exactly this float.
  void number(float value) {
    reserve(kMaxNumberChars);
    used_ += static_cast<std::size_t>(std::to_chars(buffer_ + used_, buffer_ + kCapacity, value).ptr -
                                      (buffer_ + used_));
  }
  //! Shortest text that parses back to exactly this double.
  void number(double value) {
    reserve(kMaxNumberChars);
    used_ += static_cast<std::size_t>(std::to_chars(buffer_ + used_, buffer_ + kCapacity, value).ptr -
                                      (buffer_ + used_));
  }
  template <class Int>
  void integer(Int value) {
    reserve(kMaxNumberChars);
    used_ += static_cast<std::size_t>(std::to_chars(buffer_ + used_, buffer_ + kCapacity, value).ptr -
                                      (buffer_ + used_));
  }
  //! A byte as a fraction of 255 with 4 decimals (trailing zeros dropped): reading it back as
  //! round(value * 255) gives the byte exactly, since the error is at most 0.00005 * 255 < 0.5.
  void unit_fraction(std::uint8_t byte) {
    reserve(kMaxNumberChars);
    char* first = buffer_ + used_;
    char* last = std::to_chars(first, buffer_ + kCapacity, byte / 255.0, std::chars_format::fixed, 4).ptr;
    while (last[-1] == '0') --last;
    if (last[-1] == '.') --last;
    used_ += static_cast<std::size_t>(last - first);
  }
  void flush() {
    if (used_ > 0) sink_.write(buffer_, used_);
    used_ = 0;
  }

 private:
  static constexpr std::size_t kCapacity = std::size_t{1} << 16;
  static constexpr std::size_t kMaxNumberChars = 32;
  void reserve(std::size_t n) {
    if (kCapacity - used_ < n) flush();
  }
  ByteSink& sink_;
  std::size_t used_ = 0;
  char buffer_[kCapacity];
};

//! "x y z" of vertex i: the float position, or for a shifted mesh (Mesh::global_shift) the file's own
//! coordinates in double, so that the written file has the coordinates the source had.
inline void write_position(TextWriter& writer, const Mesh& mesh, std::size_t i) {
  const auto put = [&](const auto& p) {
    writer.number(p.x());
    writer.character(' ');
    writer.number(p.y());
    writer.character(' ');
    writer.number(p.z());
  };
  if (mesh.global_shift == Vec3d::Zero()) {
    put(mesh.positions[i]);
  } else {
    put(file_position(mesh, i));
  }
}

//! A colour component given as a float in [0, 1], as a byte. Values a rounding error outside are clamped.
inline bool unit_float_to_byte(float value, std::uint8_t& byte) {
  constexpr float kSlack = 1e-3f;
  if (!(value >= -kSlack && value <= 1.0f + kSlack)) return false;
  byte = static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0f, 1.0f) * 255.0f));
  return true;
}

}  // namespace scanpaint::io::text_io
