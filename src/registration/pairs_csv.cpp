#include "registration/pairs_csv.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>

#include "core/errors.h"
#include "core/text.h"
#include "io/mapped_file.h"

namespace scanpaint::registration {
namespace {

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

enum class Form { vertex, point };

}  // namespace

std::vector<CorrespondencePair> parse_pairs_csv(std::string_view text, const Mesh& mesh,
                                                const std::filesystem::path& name) {
  std::vector<CorrespondencePair> pairs;
  std::optional<Form> form;
  std::uint64_t line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t newline = text.find('\n', pos);
    std::string_view line =
        text.substr(pos, newline == std::string_view::npos ? std::string_view::npos : newline - pos);
    pos = newline == std::string_view::npos ? text.size() : newline + 1;
    ++line_number;
    if (line_number == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // a spreadsheet's BOM
    line = trim(line);
    if (line.empty() || line.front() == '#') continue;
    const FileLocation where{line_number, std::nullopt};
    const std::vector<std::string_view> fields = split_fields(line);

    if (!form) {
      std::string header;
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (i) header.push_back(',');
        header.append(lower(fields[i]));
      }
      if (header == "vertex,tx,ty,tz") {
        form = Form::vertex;
      } else if (header == "mx,my,mz,tx,ty,tz") {
        form = Form::point;
      } else {
        throw IoError(name,
                      "expected the header 'vertex,tx,ty,tz' or 'mx,my,mz,tx,ty,tz', found '" + std::string(line) + "'",
                      where);
      }
      continue;
    }

    const std::size_t expected = *form == Form::vertex ? 4 : 6;
    if (fields.size() != expected) {
      throw IoError(
          name,
          "expected " + std::to_string(expected) + " comma-separated fields, found " + std::to_string(fields.size()),
          where);
    }
    const auto number = [&](std::size_t i) {
      const std::string_view f = fields[i];
      double value = 0;
      const auto [end, error] = std::from_chars(f.data(), f.data() + f.size(), value);
      if (f.empty() || error != std::errc() || end != f.data() + f.size()) {
        throw IoError(name, "field " + std::to_string(i + 1) + " '" + std::string(f) + "' is not a number", where);
      }
      if (!std::isfinite(value)) throw IoError(name, "field " + std::to_string(i + 1) + " is not finite", where);
      return value;
    };
    CorrespondencePair pair;
    std::size_t first_tracker = 1;
    if (*form == Form::vertex) {
      const std::string_view f = fields[0];
      unsigned long long index = 0;
      const auto [end, error] = std::from_chars(f.data(), f.data() + f.size(), index);
      if (f.empty() || error != std::errc() || end != f.data() + f.size()) {
        throw IoError(name, "vertex index '" + std::string(f) + "' is not a non-negative integer", where);
      }
      if (index >= mesh.positions.size()) {
        throw IoError(name,
                      "vertex index " + std::to_string(index) + " out of range (" +
                          std::to_string(mesh.positions.size()) + " vertices)",
                      where);
      }
      pair.mesh = mesh.positions[index].cast<double>();
    } else {
      pair.mesh = Vec3d(number(0), number(1), number(2));
      first_tracker = 3;
    }
    pair.tracker = Vec3d(number(first_tracker), number(first_tracker + 1), number(first_tracker + 2));
    pairs.push_back(pair);
  }
  if (!form) throw IoError(name, "empty file: expected the header 'vertex,tx,ty,tz' or 'mx,my,mz,tx,ty,tz'");
  return pairs;
}

std::vector<CorrespondencePair> read_pairs_csv(const std::filesystem::path& path, const Mesh& mesh) {
  const io::MappedFile file(path);
  const auto bytes = file.bytes();
  return parse_pairs_csv(std::string_view(bytes.data(), bytes.size()), mesh, path);
}

}  // namespace scanpaint::registration
