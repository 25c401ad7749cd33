#include "registration/registration_file.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "io/byte_sink.h"
#include "io/mapped_file.h"

namespace scanpaint::registration {
namespace {

using nlohmann::json;

constexpr double kMatrixTolerance = 1e-5;  // loose enough for matrices typed with six decimals

json number_or_null(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

class RecordParser {
 public:
  RecordParser(const json& root, const std::filesystem::path& name) : root_(root), name_(name) {}

  [[noreturn]] void fail(std::string_view key, const std::string& message) const {
    throw IoError(name_, "key '" + std::string(key) + "': " + message);
  }

  const json& required(std::string_view key) const {
    const auto it = root_.find(key);
    if (it == root_.end()) throw IoError(name_, "missing key '" + std::string(key) + "'");
    return *it;
  }
  const json* optional(std::string_view key) const {
    const auto it = root_.find(key);
    return it == root_.end() ? nullptr : &*it;
  }
  //! NaN when the key is absent or null.
  double optional_number(std::string_view key) const {
    const json* value = optional(key);
    return value && !value->is_null() ? finite_number(key, *value) : std::numeric_limits<double>::quiet_NaN();
  }

  double finite_number(std::string_view key, const json& value) const {
    if (value.is_null()) fail(key, "is null (not a number)");
    if (!value.is_number()) fail(key, "expected a number, found " + std::string(value.type_name()));
    const double x = value.get<double>();
    if (!std::isfinite(x)) fail(key, "is not finite");
    return x;
  }

  Eigen::Matrix4d matrix(std::string_view key, const json& value) const {
    Eigen::Matrix4d m;
    if (!value.is_array()) fail(key, "expected 4 arrays of 4 numbers or 16 numbers");
    if (value.size() == 16) {
      for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = finite_number(key, value[static_cast<std::size_t>(i)]);
    } else if (value.size() == 4) {
      for (std::size_t r = 0; r < 4; ++r) {
        const json& row = value[r];
        if (!row.is_array() || row.size() != 4) fail(key, "row " + std::to_string(r) + " is not 4 numbers");
        for (std::size_t c = 0; c < 4; ++c) m(static_cast<int>(r), static_cast<int>(c)) = finite_number(key, row[c]);
      }
    } else {
      fail(key, "expected 4 rows or 16 numbers, found " + std::to_string(value.size()) + " entries");
    }
    return m;
  }

  LengthUnit unit(std::string_view key, const json& value) const {
    if (!value.is_string()) fail(key, "expected a unit string (in, cm, mm, m, unknown)");
    try {
      return parse_length_unit(value.get<std::string>());
    } catch (const InvalidInput& e) {
      fail(key, e.what());
    }
  }

  RegistrationRecord parse() const {
    if (!root_.is_object()) throw IoError(name_, "expected a JSON object at the top level");
    RegistrationRecord record;

    const Eigen::Matrix4d m = matrix("mesh_from_tracker", required("mesh_from_tracker"));
    try {
      record.mesh_from_tracker = Similarity::from_matrix(m, kMatrixTolerance);
    } catch (const InvalidInput& e) {
      fail("mesh_from_tracker", e.what());
    }
    if (const json* scale = optional("scale")) {
      const double s = finite_number("scale", *scale);
      if (!(std::abs(s - record.mesh_from_tracker.scale) <= kMatrixTolerance * record.mesh_from_tracker.scale)) {
        fail("scale", "value " + std::to_string(s) + " disagrees with the scale of mesh_from_tracker (" +
                          std::to_string(record.mesh_from_tracker.scale) + ")");
      }
    }

    // Only the matrix is required: a REG.json written by another tool may carry no quality report. Absent
    // (or null) quality values read as unknown: NaN residuals, 0 iterations, not converged, no method.
    record.rms = optional_number("rms");
    if (record.rms < 0) fail("rms", "is negative");
    record.rms_mm = optional_number("rms_mm");
    if (record.rms_mm < 0) fail("rms_mm", "is negative");
    record.inlier_fraction = optional_number("inlier_fraction");
    if (record.inlier_fraction < 0 || record.inlier_fraction > 1) fail("inlier_fraction", "is outside [0, 1]");

    if (const json* iterations = optional("iterations"); iterations && !iterations->is_null()) {
      const double iterations_value = finite_number("iterations", *iterations);
      if (iterations_value < 0 || iterations_value != std::floor(iterations_value) || iterations_value > 1e9) {
        fail("iterations", "expected a non-negative integer");
      }
      record.iterations = static_cast<int>(iterations_value);
    }
    if (const json* converged = optional("converged"); converged && !converged->is_null()) {
      if (!converged->is_boolean()) fail("converged", "expected true or false");
      record.converged = converged->get<bool>();
    }
    if (const json* method = optional("method"); method && !method->is_null()) {
      if (!method->is_string()) fail("method", "expected a string");
      record.method = method->get<std::string>();
    }

    if (const json* timings = optional("timings_ms")) {
      if (!timings->is_object()) fail("timings_ms", "expected an object of numbers");
      for (const auto& [step, value] : timings->items()) {
        const std::string key = "timings_ms." + step;
        record.timings_ms[step] = finite_number(key, value);
      }
    }
    if (const json* units = optional("tracker_units")) record.tracker_units = unit("tracker_units", *units);
    if (const json* units = optional("mesh_units")) record.mesh_units = unit("mesh_units", *units);
    if (const json* confidence = optional("confidence"); confidence && !confidence->is_null()) {
      const double c = finite_number("confidence", *confidence);
      if (c < 0 || c > 1) fail("confidence", "is outside [0, 1]");
      record.confidence = c;
    }
    if (const json* ambiguous = optional("ambiguous"); ambiguous && !ambiguous->is_null()) {
      if (!ambiguous->is_boolean()) fail("ambiguous", "expected true or false");
      record.ambiguous = ambiguous->get<bool>();
    }
    if (const json* rejected = optional("rejected_samples"); rejected && !rejected->is_null()) {
      const double n = finite_number("rejected_samples", *rejected);
      if (n < 0 || n != std::floor(n) || n > 1e15) fail("rejected_samples", "expected a non-negative integer");
      record.rejected_samples = static_cast<std::size_t>(n);
    }
    if (const json* warnings = optional("warnings")) {
      if (!warnings->is_array()) fail("warnings", "expected an array of strings");
      for (const json& w : *warnings) {
        if (!w.is_string()) fail("warnings", "expected an array of strings");
        record.warnings.push_back(w.get<std::string>());
      }
    }
    return record;
  }

 private:
  const json& root_;
  const std::filesystem::path& name_;
};

}  // namespace

std::string registration_to_json(const RegistrationRecord& record) {
  json root = json::object();
  const Eigen::Matrix4d m = record.mesh_from_tracker.matrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  root["mesh_from_tracker"] = rows;
  root["scale"] = record.mesh_from_tracker.scale;
  root["rms"] = number_or_null(record.rms);
  root["rms_mm"] = number_or_null(record.rms_mm);
  root["inlier_fraction"] = number_or_null(record.inlier_fraction);
  root["iterations"] = record.iterations;
  root["converged"] = record.converged;
  root["method"] = record.method;
  json timings = json::object();
  for (const auto& [step, ms] : record.timings_ms) timings[step] = ms;
  root["timings_ms"] = timings;
  root["tracker_units"] = std::string(to_string(record.tracker_units));
  root["mesh_units"] = std::string(to_string(record.mesh_units));
  root["confidence"] = record.confidence ? json(*record.confidence) : json(nullptr);
  root["ambiguous"] = record.ambiguous;
  root["rejected_samples"] = record.rejected_samples;
  root["warnings"] = record.warnings;
  return root.dump(2) + "\n";
}

void write_registration(const RegistrationRecord& record, const std::filesystem::path& path) {
  io::write_file_atomically(path, registration_to_json(record));
}

RegistrationRecord parse_registration_json(std::string_view text, const std::filesystem::path& name) {
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    const std::size_t end = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    const auto line =
        1 + static_cast<std::uint64_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
    throw IoError(name, std::string("invalid JSON: ") + e.what(), FileLocation{line, std::nullopt});
  } catch (const json::exception& e) {  // not a parse_error: e.g. a number too large for a double (fuzzer find)
    throw IoError(name, std::string("invalid JSON: ") + e.what());
  }
  return RecordParser(root, name).parse();
}

RegistrationRecord read_registration(const std::filesystem::path& path) {
  const io::MappedFile file(path);
  const auto bytes = file.bytes();
  return parse_registration_json(std::string_view(bytes.data(), bytes.size()), path);
}

}  // namespace scanpaint::registration
