#include "tracking/dtrack_protocol.h"

#include <charconv>
#include <cmath>
#include <limits>

#include "core/errors.h"

namespace scanpaint::tracking::dtrack {
namespace dtrack_detail {

// A decoding failure inside one line; decode_frame adds the line number and identifier.
struct LineError {
  std::string message;
};

// Which item of a line a message is about ("body 2 of 3: rotation", "b4", "frame counter"), rendered only
// when there is an error, so that decoding a good frame builds no strings.
struct Item {
  const char* kind = nullptr;  // "body", "Flystick"
  std::uint32_t index = 0;     // 0-based
  std::uint32_t count = 0;
  std::string prefix() const {
    return kind ? std::string(kind) + " " + std::to_string(std::uint64_t{index} + 1) + " of " + std::to_string(count) + ": " : std::string();
  }
};
struct Where {
  const Item* item = nullptr;
  const char* part = "";
  int part_index = -1;  // appended to part when set: "b" 4 -> "b4"
  std::string text() const {
    std::string out = item ? item->prefix() : std::string();
    out += part;
    if (part_index >= 0) out += std::to_string(part_index);
    return out;
  }
};

bool is_line_end(char c) { return c == '\r' || c == '\n'; }
bool is_token_end(char c) { return c == ' ' || c == '[' || c == ']'; }

// Reads the numbers of one line, block by block. Errors are thrown as LineError and caught in decode_frame
// (within this file only: nothing leaves decode_frame but its result).
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}

  void skip_spaces() {
    while (pos_ < text_.size() && text_[pos_] == ' ') ++pos_;
  }
  bool at_end() {
    skip_spaces();
    return pos_ >= text_.size();
  }
  //! The next token outside a block (a count, a timestamp).
  std::string_view token(const char* what) {
    skip_spaces();
    if (pos_ >= text_.size()) throw LineError{std::string("missing ") + what};
    if (text_[pos_] == '[' || text_[pos_] == ']') throw LineError{std::string("expected ") + what + ", found '" + text_[pos_] + "'"};
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_token_end(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  //! The tokens of the next `[...]` block into `out` (cleared first). `where` names the block in errors.
  void block(std::vector<std::string_view>& out, const Where& where) {
    out.clear();
    skip_spaces();
    if (pos_ >= text_.size()) throw LineError{where.text() + " block missing (the line ends)"};
    if (text_[pos_] != '[') throw LineError{where.text() + " block missing (found '" + printable(text_[pos_]) + "')"};
    ++pos_;
    while (true) {
      skip_spaces();
      if (pos_ >= text_.size()) throw LineError{where.text() + " block not closed (the line ends)"};
      if (text_[pos_] == ']') {
        ++pos_;
        return;
      }
      if (text_[pos_] == '[') throw LineError{where.text() + " block not closed before the next '['"};
      const std::size_t start = pos_;
      while (pos_ < text_.size() && !is_token_end(text_[pos_])) ++pos_;
      out.push_back(text_.substr(start, pos_ - start));
    }
  }
  static std::string printable(char c) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) return std::string(1, c);
    static const char* digits = "0123456789abcdef";
    return std::string("\\x") + digits[u >> 4] + digits[u & 15];
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
};

// A token or line identifier as messages show it: printable, at most 24 characters.
std::string shown(std::string_view id) {
  std::string out;
  for (char c : id.substr(0, 24)) out += LineCursor::printable(c);
  if (id.size() > 24) out += "...";
  return out;
}
std::string quoted(std::string_view token) { return "'" + shown(token) + "'"; }

double to_double(std::string_view token, const Where& what) {
  double v = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec != std::errc() || end != token.data() + token.size()) throw LineError{what.text() + ": " + quoted(token) + " is not a number"};
  if (!std::isfinite(v)) throw LineError{what.text() + ": " + quoted(token) + " is not finite"};
  return v;
}

template <typename Int>
Int to_integer(std::string_view token, const Where& what) {
  Int v = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec == std::errc::result_out_of_range) throw LineError{what.text() + ": " + quoted(token) + " is out of range"};
  if (ec != std::errc() || end != token.data() + token.size()) throw LineError{what.text() + ": " + quoted(token) + " is not an integer"};
  return v;
}

int to_id(std::string_view token, const Where& what) {
  const int id = to_integer<int>(token, what);
  if (id < 0) throw LineError{what.text() + ": " + quoted(token) + " is negative"};
  return id;
}

void need(const std::vector<std::string_view>& tokens, std::size_t n, const Where& block) {
  if (tokens.size() < n) {
    throw LineError{block.text() + " block has " + std::to_string(tokens.size()) + " number" + (tokens.size() == 1 ? "" : "s") +
                    ", needs " + std::to_string(n)};
  }
  // Extra numbers are allowed (older DTrack2 appends Euler angles) but must still be numbers.
  for (std::size_t i = n; i < tokens.size(); ++i) {
    double v = 0;
    const auto [end, ec] = std::from_chars(tokens[i].data(), tokens[i].data() + tokens[i].size(), v);
    if (ec != std::errc() || end != tokens[i].data() + tokens[i].size() || !std::isfinite(v)) {
      throw LineError{block.text() + " block, extra value " + std::to_string(i + 1) + ": " + quoted(tokens[i]) + " is not a number"};
    }
  }
}

Eigen::Vector3d position_of(const std::vector<std::string_view>& tokens, const Item& item) {
  need(tokens, 3, {&item, "position"});
  return {to_double(tokens[0], {&item, "x"}), to_double(tokens[1], {&item, "y"}), to_double(tokens[2], {&item, "z"})};
}

Eigen::Matrix3d rotation_of(const std::vector<std::string_view>& tokens, const Item& item) {
  need(tokens, 9, {&item, "rotation"});
  Eigen::Matrix3d r;
  // Column by column: b0 b1 b2 is the first column.
  for (int i = 0; i < 9; ++i) r(i % 3, i / 3) = to_double(tokens[static_cast<std::size_t>(i)], {&item, "b", i});
  return r;
}

void expect_line_end(LineCursor& cursor, std::size_t announced, const char* items) {
  if (!cursor.at_end()) {
    throw LineError{"text after the last of the " + std::to_string(announced) + " " + items + " announced"};
  }
}

void decode_6d(LineCursor& cursor, Frame& out, std::vector<std::string_view>& tokens) {
  const auto n = to_integer<std::uint32_t>(cursor.token("body count"), {nullptr, "body count"});
  out.bodies.reserve(std::min<std::size_t>(n, 64));
  for (std::uint32_t i = 0; i < n; ++i) {
    const Item item{"body", i, n};
    Body b;
    cursor.block(tokens, {&item, "[id qu]"});
    need(tokens, 2, {&item, "[id qu]"});
    b.id = to_id(tokens[0], {&item, "id"});
    b.quality = to_double(tokens[1], {&item, "quality"});
    cursor.block(tokens, {&item, "position"});
    b.position_mm = position_of(tokens, item);
    cursor.block(tokens, {&item, "rotation"});
    b.rotation = rotation_of(tokens, item);
    out.bodies.push_back(b);
  }
  expect_line_end(cursor, n, "bodies");
}

void check_flystick_order(int id, const Item& item) {
  // DTrack lists every defined Flystick in id order, tracked or not; ART's SDK refuses gaps.
  if (static_cast<std::uint32_t>(id) != item.index) {
    throw LineError{item.prefix() + "id " + std::to_string(id) + " out of order (expected " + std::to_string(item.index) + ")"};
  }
}

std::vector<Flystick> decode_6df(LineCursor& cursor, std::vector<std::string_view>& tokens) {
  const auto n = to_integer<std::uint32_t>(cursor.token("Flystick count"), {nullptr, "Flystick count"});
  std::vector<Flystick> out;
  out.reserve(std::min<std::size_t>(n, 16));
  for (std::uint32_t i = 0; i < n; ++i) {
    const Item item{"Flystick", i, n};
    Flystick f;
    cursor.block(tokens, {&item, "[id qu bt]"});
    need(tokens, 3, {&item, "[id qu bt]"});
    f.id = to_id(tokens[0], {&item, "id"});
    check_flystick_order(f.id, item);
    f.quality = to_double(tokens[1], {&item, "quality"});
    f.buttons = to_integer<std::uint32_t>(tokens[2], {&item, "buttons"});
    f.button_count = kOldFlystickButtons;
    cursor.block(tokens, {&item, "position"});
    f.position_mm = position_of(tokens, item);
    cursor.block(tokens, {&item, "rotation"});
    f.rotation = rotation_of(tokens, item);
    const double x = (f.buttons & 0x20u) ? -1.0 : (f.buttons & 0x80u) ? 1.0 : 0.0;
    const double y = (f.buttons & 0x10u) ? -1.0 : (f.buttons & 0x40u) ? 1.0 : 0.0;
    f.controllers = {x, y};
    out.push_back(std::move(f));
  }
  expect_line_end(cursor, n, "Flysticks");
  return out;
}

std::vector<Flystick> decode_6df2(LineCursor& cursor, std::vector<std::string_view>& tokens) {
  const auto defined = to_integer<std::uint32_t>(cursor.token("number of defined Flysticks"), {nullptr, "number of defined Flysticks"});
  const auto n = to_integer<std::uint32_t>(cursor.token("Flystick count"), {nullptr, "Flystick count"});
  if (n > defined) {
    throw LineError{"Flystick count " + std::to_string(n) + " is more than the " + std::to_string(defined) + " defined"};
  }
  std::vector<Flystick> out;
  out.reserve(std::min<std::size_t>(n, 16));
  for (std::uint32_t i = 0; i < n; ++i) {
    const Item item{"Flystick", i, n};
    Flystick f;
    cursor.block(tokens, {&item, "[id qu nbt nct]"});
    need(tokens, 4, {&item, "[id qu nbt nct]"});
    f.id = to_id(tokens[0], {&item, "id"});
    check_flystick_order(f.id, item);
    f.quality = to_double(tokens[1], {&item, "quality"});
    const int buttons = to_id(tokens[2], {&item, "number of buttons"});
    const int controllers = to_id(tokens[3], {&item, "number of controllers"});
    if (buttons > kMaxFlystickButtons) {
      throw LineError{item.prefix() + std::to_string(buttons) + " buttons, at most " + std::to_string(kMaxFlystickButtons)};
    }
    if (controllers > kMaxFlystickControllers) {
      throw LineError{item.prefix() + std::to_string(controllers) + " controllers, at most " + std::to_string(kMaxFlystickControllers)};
    }
    f.button_count = buttons;
    cursor.block(tokens, {&item, "position"});
    f.position_mm = position_of(tokens, item);
    cursor.block(tokens, {&item, "rotation"});
    f.rotation = rotation_of(tokens, item);
    // ceil(nbt / 32) integers of button bits (at most one, with at most 16 buttons), then the controllers.
    const std::size_t words = static_cast<std::size_t>((buttons + 31) / 32);
    cursor.block(tokens, {&item, "buttons and controllers"});
    need(tokens, words + static_cast<std::size_t>(controllers), {&item, "buttons and controllers"});
    if (words > 0) {
      f.buttons = to_integer<std::uint32_t>(tokens[0], {&item, "button bits"});
      const std::uint32_t allowed = buttons >= 32 ? ~0u : ((1u << buttons) - 1u);
      if ((f.buttons & ~allowed) != 0) {
        throw LineError{item.prefix() + "button bits " + std::to_string(f.buttons) + " name buttons beyond its " + std::to_string(buttons)};
      }
    }
    f.controllers.reserve(static_cast<std::size_t>(controllers));
    for (int c = 0; c < controllers; ++c) {
      const double v = to_double(tokens[words + static_cast<std::size_t>(c)], {&item, "controller ", c});
      if (v < -1.0 || v > 1.0) throw LineError{item.prefix() + "controller " + std::to_string(c) + " is " + std::to_string(v) + ", outside -1..1"};
      f.controllers.push_back(v);
    }
    out.push_back(std::move(f));
  }
  expect_line_end(cursor, n, "Flysticks");
  return out;
}

// The decoder proper; LineError and the line number leave through `error`.
bool decode_lines(std::string_view datagram, Frame& frame, DecodeError& error) {
  std::vector<std::string_view> tokens;
  tokens.reserve(16);
  std::size_t pos = 0;
  std::size_t line_number = 0;
  bool have_fr = false, have_ts = false, have_6dcal = false, have_6d = false;
  std::optional<std::vector<Flystick>> old_flysticks, new_flysticks;
  while (pos < datagram.size()) {
    // Any run of CR and LF ends a line; each end counts as one line for the numbers in messages.
    if (is_line_end(datagram[pos])) {
      if (datagram[pos] == '\n' || pos + 1 >= datagram.size() || datagram[pos + 1] != '\n') ++line_number;
      ++pos;
      continue;
    }
    if (datagram[pos] == '\0') break;  // DTrack's SDK stops at a NUL after a line break
    std::size_t end = pos;
    while (end < datagram.size() && !is_line_end(datagram[end])) ++end;
    const std::string_view line = datagram.substr(pos, end - pos);
    pos = end;
    const std::size_t shown_line = line_number + 1;
    const std::size_t space = line.find(' ');
    const std::string_view id = line.substr(0, space);
    LineCursor cursor(space == std::string_view::npos ? std::string_view{} : line.substr(space + 1));
    auto fail = [&](const std::string& message) {
      error.line = shown_line;
      error.message = "line " + std::to_string(shown_line) + " (" + shown(id) + "): " + message;
      return false;
    };
    try {
      if (!have_fr) {
        if (id != "fr") return fail("the first line must be the frame counter 'fr'");
        frame.frame = to_integer<std::uint32_t>(cursor.token("frame counter"), {nullptr, "frame counter"});
        if (!cursor.at_end()) return fail("text after the frame counter");
        have_fr = true;
      } else if (id == "fr") {
        return fail("a second frame counter");
      } else if (id == "ts" || id == "ts2") {
        if (have_ts) return fail("a second timestamp");
        have_ts = true;
        if (id == "ts") {
          const double t = to_double(cursor.token("timestamp"), {nullptr, "timestamp"});
          if (t < 0 || t >= kSecondsPerDay + 1) return fail("timestamp " + std::to_string(t) + " is not a time of day in seconds");
          frame.time_of_day_s = t;
        } else {
          const auto s = to_integer<std::int64_t>(cursor.token("epoch seconds"), {nullptr, "epoch seconds"});
          const auto us = to_integer<std::uint32_t>(cursor.token("microseconds"), {nullptr, "microseconds"});
          const auto latency = to_integer<std::uint32_t>(cursor.token("latency"), {nullptr, "latency"});
          if (s < 0) return fail("epoch seconds are negative");
          if (us >= 1000000) return fail("microseconds " + std::to_string(us) + " are not below 1000000");
          frame.epoch_s = s;
          frame.epoch_us = us;
          frame.latency_us = latency;
          frame.time_of_day_s = static_cast<double>(s % 86400) + static_cast<double>(us) * 1e-6;
        }
        if (!cursor.at_end()) return fail("text after the timestamp");
      } else if (id == "6dcal") {
        if (have_6dcal) return fail("a second 6dcal line");
        have_6dcal = true;
        frame.calibrated_bodies = to_integer<std::uint32_t>(cursor.token("number of calibrated bodies"), {nullptr, "number of calibrated bodies"});
        if (!cursor.at_end()) return fail("text after the number of calibrated bodies");
      } else if (id == "6d") {
        if (have_6d) return fail("a second 6d line");
        have_6d = true;
        decode_6d(cursor, frame, tokens);
      } else if (id == "6df") {
        if (old_flysticks) return fail("a second 6df line");
        old_flysticks = decode_6df(cursor, tokens);
      } else if (id == "6df2") {
        if (new_flysticks) return fail("a second 6df2 line");
        new_flysticks = decode_6df2(cursor, tokens);
      } else {
        ++frame.skipped_lines;  // 3d, 6di, 6dmt2, gl, ... and whatever later versions add
      }
    } catch (const LineError& e) {
      return fail(e.message);
    }
  }
  if (!have_fr) {
    error.line = 0;
    error.message = "no frame counter: the datagram holds no lines";
    return false;
  }
  // Both Flystick formats may be enabled at once; the new one carries more.
  if (new_flysticks) {
    frame.flysticks = std::move(*new_flysticks);
    frame.flystick_format = FlystickFormat::new_6df2;
  } else if (old_flysticks) {
    frame.flysticks = std::move(*old_flysticks);
    frame.flystick_format = FlystickFormat::old_6df;
  }
  return true;
}

void append_fixed(std::string& out, double v, int decimals, const char* what) {
  if (!std::isfinite(v)) throw InvalidInput(std::string("dtrack: ") + what + " is not finite");
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::fixed, decimals);
  if (ec != std::errc()) throw InvalidInput(std::string("dtrack: ") + what + " does not fit a line");
  out.append(buffer, end);
}

template <typename Int>
void append_integer(std::string& out, Int v) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  (void)ec;  // 32 characters hold any 64-bit integer
  out.append(buffer, end);
}

void append_pose(std::string& out, const Eigen::Vector3d& position_mm, const Eigen::Matrix3d& rotation) {
  out += '[';
  for (int i = 0; i < 3; ++i) {
    if (i) out += ' ';
    append_fixed(out, position_mm[i], 3, "a position");
  }
  out += "][";
  for (int i = 0; i < 9; ++i) {
    if (i) out += ' ';
    append_fixed(out, rotation(i % 3, i / 3), 6, "a rotation entry");
  }
  out += ']';
}

}  // namespace dtrack_detail

const Body* Frame::body(int id) const {
  for (const auto& b : bodies)
    if (b.id == id) return &b;
  return nullptr;
}

const Flystick* Frame::flystick(int id) const {
  for (const auto& f : flysticks)
    if (f.id == id) return &f;
  return nullptr;
}

DecodeResult decode_frame(std::string_view datagram) {
  DecodeResult result;
  if (datagram.size() > kMaxDatagramBytes) {
    result.error.message = "datagram of " + std::to_string(datagram.size()) + " bytes, more than a DTrack frame's " +
                           std::to_string(kMaxDatagramBytes);
    return result;
  }
  Frame frame;
  if (dtrack_detail::decode_lines(datagram, frame, result.error)) result.frame = std::move(frame);
  return result;
}

std::optional<Eigen::Quaterniond> rotation_to_quaternion(const Eigen::Matrix3d& rotation, double tolerance) {
  if (!rotation.allFinite()) return std::nullopt;
  const double off = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(off <= tolerance) || !(std::abs(rotation.determinant() - 1.0) <= tolerance)) return std::nullopt;
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (!q.coeffs().allFinite()) return std::nullopt;
  return q;
}

std::string encode_frame(const Frame& frame, const EncodeOptions& options) {
  using namespace dtrack_detail;
  const std::string& eol = options.line_end;
  std::string out;
  out.reserve(128 + 160 * (frame.bodies.size() + frame.flysticks.size()));
  out += "fr ";
  append_integer(out, frame.frame);
  out += eol;
  if (frame.time_of_day_s) {
    if (options.use_ts2) {
      if (!frame.epoch_s || !frame.epoch_us) throw InvalidInput("dtrack: ts2 needs the epoch seconds and microseconds");
      out += "ts2 ";
      append_integer(out, *frame.epoch_s);
      out += ' ';
      append_integer(out, *frame.epoch_us);
      out += ' ';
      append_integer(out, frame.latency_us.value_or(0));
    } else {
      out += "ts ";
      append_fixed(out, *frame.time_of_day_s, 6, "the timestamp");
    }
    out += eol;
  }
  if (frame.calibrated_bodies) {
    out += "6dcal ";
    append_integer(out, *frame.calibrated_bodies);
    out += eol;
  }
  out += "6d ";
  append_integer(out, frame.bodies.size());
  for (const Body& b : frame.bodies) {
    out += " [";
    append_integer(out, b.id);
    out += ' ';
    append_fixed(out, b.quality, 3, "a quality");
    out += ']';
    append_pose(out, b.position_mm, b.rotation);
  }
  out += eol;
  if (frame.flystick_format) {
    const bool old_format = *frame.flystick_format == FlystickFormat::old_6df;
    out += old_format ? "6df " : "6df2 ";
    append_integer(out, frame.flysticks.size());
    if (!old_format) {
      out += ' ';
      append_integer(out, frame.flysticks.size());
    }
    for (std::size_t i = 0; i < frame.flysticks.size(); ++i) {
      const Flystick& f = frame.flysticks[i];
      if (f.id < 0 || static_cast<std::size_t>(f.id) != i) throw InvalidInput("dtrack: Flysticks must be listed in id order 0, 1, ...");
      out += " [";
      append_integer(out, f.id);
      out += ' ';
      append_fixed(out, f.quality, 3, "a quality");
      out += ' ';
      if (old_format) {
        append_integer(out, f.buttons);
      } else {
        if (f.button_count < 0 || f.button_count > kMaxFlystickButtons ||
            f.controllers.size() > static_cast<std::size_t>(kMaxFlystickControllers)) {
          throw InvalidInput("dtrack: a 6df2 Flystick has at most 16 buttons and 8 controllers");
        }
        append_integer(out, f.button_count);
        out += ' ';
        append_integer(out, f.controllers.size());
      }
      out += ']';
      append_pose(out, f.position_mm, f.rotation);
      if (!old_format) {
        out += '[';
        bool first = true;
        if (f.button_count > 0) {
          append_integer(out, f.buttons & ((1u << f.button_count) - 1u));
          first = false;
        }
        for (double c : f.controllers) {
          if (!first) out += ' ';
          first = false;
          if (c < -1.0 || c > 1.0) throw InvalidInput("dtrack: a controller value is outside -1..1");
          append_fixed(out, c, 3, "a controller value");
        }
        out += ']';
      }
    }
    out += eol;
  }
  return out;
}

}  // namespace scanpaint::tracking::dtrack
