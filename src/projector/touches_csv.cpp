#include "projector/touches_csv.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>

#include "core/errors.h"
#include "core/text.h"
#include "io/byte_sink.h"
#include "io/mapped_file.h"

namespace scanpaint::projector {
namespace {

constexpr std::array<std::string_view, 5> kColumns = {"x", "y", "z", "u", "v"};

std::vector<std::string_view> split_touch_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

std::string lowercase(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

void append_number(std::string& out, double x) {
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, x);
  (void)error;
  out.append(buffer, end);
}

}  // namespace

std::vector<Touch> parse_touches_csv(std::string_view text, const std::filesystem::path& name) {
  std::vector<Touch> touches;
  bool header_seen = false;
  std::uint64_t line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t newline = text.find('\n', pos);
    std::string_view line = text.substr(pos, newline == std::string_view::npos ? std::string_view::npos : newline - pos);
    pos = newline == std::string_view::npos ? text.size() : newline + 1;
    ++line_number;
    if (line_number == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // a spreadsheet's BOM
    line = trim(line);
    if (line.empty() || line.front() == '#') continue;
    const FileLocation where{line_number, std::nullopt};
    const std::vector<std::string_view> fields = split_touch_fields(line);
    if (!header_seen) {
      bool ok = fields.size() == kColumns.size();
      for (std::size_t i = 0; ok && i < fields.size(); ++i) ok = lowercase(fields[i]) == kColumns[i];
      if (!ok) throw IoError(name, "expected the header 'x,y,z,u,v', found '" + std::string(line) + "'", where);
      header_seen = true;
      continue;
    }
    if (fields.size() != kColumns.size()) {
      throw IoError(name, "expected 5 comma-separated fields (x,y,z,u,v), found " + std::to_string(fields.size()), where);
    }
    std::array<double, 5> values{};
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view f = fields[i];
      const std::string column = "column " + std::to_string(i + 1) + " (" + std::string(kColumns[i]) + ")";
      const char* first = f.data();
      const char* last = f.data() + f.size();
      if (first != last && *first == '+') ++first;
      const auto [end, error] = std::from_chars(first, last, values[i]);
      if (f.empty() || error == std::errc::invalid_argument || end != last) {
        throw IoError(name, column + ": '" + std::string(f) + "' is not a number", where);
      }
      if (error == std::errc::result_out_of_range || !std::isfinite(values[i])) {
        throw IoError(name, column + ": '" + std::string(f) + "' is not a finite number", where);
      }
    }
    Touch touch;
    touch.tracker = Eigen::Vector3d(values[0], values[1], values[2]);
    touch.pixel = Eigen::Vector2d(values[3], values[4]);
    touches.push_back(touch);
  }
  if (!header_seen) throw IoError(name, "empty file: expected the header 'x,y,z,u,v'");
  return touches;
}

std::vector<Touch> read_touches_csv(const std::filesystem::path& path) {
  const io::MappedFile file(path);
  const auto bytes = file.bytes();
  return parse_touches_csv(std::string_view(bytes.data(), bytes.size()), path);
}

std::string touches_to_csv(std::span<const Touch> touches) {
  std::string out = "x,y,z,u,v\n";
  for (const Touch& t : touches) {
    const double values[5] = {t.tracker.x(), t.tracker.y(), t.tracker.z(), t.pixel.x(), t.pixel.y()};
    for (int i = 0; i < 5; ++i) {
      if (i) out.push_back(',');
      append_number(out, values[i]);
    }
    out.push_back('\n');
  }
  return out;
}

void write_touches_csv(std::span<const Touch> touches, const std::filesystem::path& path) {
  io::write_file_atomically(path, touches_to_csv(touches));
}

}  // namespace scanpaint::projector
