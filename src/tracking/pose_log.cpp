#include "tracking/pose_log.h"

#include <array>
#include <charconv>
#include <cmath>
#include <system_error>

#include "core/errors.h"
#include "core/text.h"
#include "io/mapped_file.h"

namespace scanpaint::tracking {
namespace {

constexpr std::string_view kColumns[] = {"t", "x", "y", "z", "qw", "qx", "qy", "qz", "pressed"};
constexpr std::size_t kBaseColumns = 9;
constexpr std::string_view kLayout = "t,x,y,z,qw,qx,qy,qz,pressed[,station][,force]";
constexpr int kMaxStation = 64;

std::string quoted(std::string_view token) {
  std::string out = "'";
  for (char c : token.substr(0, 40)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (token.size() > 40) out += "...";
  return out + "'";
}

std::vector<std::string_view> split_commas(std::string_view line) {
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

void append_number(std::string& out, double value) {
  std::array<char, 32> buffer{};
  auto [ptr, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (ec != std::errc()) throw InvalidInput("pose log: cannot format a number");
  out.append(buffer.data(), ptr);
}

void check_writable(const PoseSample& s, std::size_t index) {
  const bool finite = std::isfinite(s.t_s) && s.position.allFinite() && std::isfinite(s.orientation.w()) &&
                      s.orientation.vec().allFinite();
  if (!finite) throw InvalidInput("pose log: sample " + std::to_string(index) + " has a non-finite value");
  if (s.station < 1 || s.station > kMaxStation) {
    throw InvalidInput("pose log: sample " + std::to_string(index) + " has station " + std::to_string(s.station) +
                       " (1.." + std::to_string(kMaxStation) + " allowed)");
  }
  if (!(s.force >= 0.0f && s.force <= 1.0f)) {
    throw InvalidInput("pose log: sample " + std::to_string(index) + " has force " + std::to_string(s.force) +
                       " (0..1 allowed)");
  }
}

void format_line(std::string& out, const PoseSample& s, bool with_station, bool with_force) {
  // Normalized on the way out so that a log written from slightly drifted quaternions still reads back.
  const Eigen::Quaterniond q = s.orientation.normalized();
  append_number(out, s.t_s);
  for (double v : {s.position.x(), s.position.y(), s.position.z(), q.w(), q.x(), q.y(), q.z()}) {
    out += ',';
    append_number(out, v);
  }
  out += s.pressed ? ",1" : ",0";
  if (with_station) {
    out += ',';
    out += std::to_string(s.station);
  }
  if (with_force) {
    out += ',';
    std::array<char, 32> buffer{};
    auto [ptr, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), s.force);
    if (ec != std::errc()) throw InvalidInput("pose log: cannot format a number");
    out.append(buffer.data(), ptr);
  }
  out += '\n';
}

std::string header(bool with_station, bool with_force) {
  std::string out;
  for (std::size_t i = 0; i < kBaseColumns; ++i) {
    if (i) out += ',';
    out += kColumns[i];
  }
  if (with_station) out += ",station";
  if (with_force) out += ",force";
  return out + "\n";
}

bool wants_column(OptionalColumn column, bool needed, const char* what) {
  if (column == OptionalColumn::never && needed) {
    throw InvalidInput(std::string("pose log: samples with ") + what + " need the " + what + " column");
  }
  return column == OptionalColumn::always || (column == OptionalColumn::automatic && needed);
}

}  // namespace

std::vector<PoseSample> parse_pose_log(std::string_view text, const std::filesystem::path& name,
                                       std::vector<std::uint64_t>* lines) {
  std::vector<PoseSample> samples;
  if (lines) lines->clear();
  std::uint64_t line_number = 0;
  std::size_t pos = 0;
  std::size_t columns = 0;
  std::size_t station_column = 0, force_column = 0;  // 0: absent
  double previous_t = -INFINITY;
  auto fail = [&](const std::string& message) -> IoError {
    return IoError(name, message, FileLocation{line_number, std::nullopt});
  };

  while (pos < text.size() || line_number == 0) {
    const std::size_t end = text.find('\n', pos);
    const std::string_view raw = text.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos);
    pos = end == std::string_view::npos ? text.size() : end + 1;
    ++line_number;
    const std::string_view line = trim(raw);

    if (line_number == 1) {
      const auto fields = split_commas(line);
      if (fields.size() < kBaseColumns || fields.size() > kBaseColumns + 2) {
        throw fail("bad header " + quoted(line) + ": expected " + std::string(kLayout));
      }
      for (std::size_t i = 0; i < fields.size(); ++i) {
        const std::string_view expected = i < kBaseColumns                              ? kColumns[i]
                                          : i == kBaseColumns && fields[i] == "station" ? "station"
                                                                                        : "force";
        if (fields[i] != expected) {
          throw fail("bad header: column " + std::to_string(i + 1) + " is " + quoted(fields[i]) + ", expected '" +
                     std::string(expected) + "' (" + std::string(kLayout) + ")");
        }
        if (expected == "station") station_column = i;
        if (expected == "force") force_column = i;
      }
      if (fields.size() == kBaseColumns + 2 && station_column != kBaseColumns) {
        throw fail("bad header " + quoted(line) + ": expected " + std::string(kLayout));
      }
      columns = fields.size();
      if (pos >= text.size()) break;
      continue;
    }
    if (line.empty()) continue;

    const auto fields = split_commas(line);
    if (fields.size() != columns) {
      throw fail(std::to_string(fields.size()) + " columns, expected " + std::to_string(columns));
    }
    std::array<double, 8> values{};
    for (std::size_t i = 0; i < 8; ++i) {
      const std::string_view f = fields[i];
      const char* first = f.data();
      const char* last = f.data() + f.size();
      if (first != last && *first == '+') ++first;
      auto [ptr, ec] = std::from_chars(first, last, values[i]);
      if (f.empty() || ptr != last || ec != std::errc()) {
        throw fail("column " + std::string(kColumns[i]) + ": " + quoted(f) + " is not a number");
      }
      if (!std::isfinite(values[i])) {
        throw fail("column " + std::string(kColumns[i]) + ": " + quoted(f) + " is not finite");
      }
    }
    PoseSample s;
    s.t_s = values[0];
    s.position = {values[1], values[2], values[3]};
    const Eigen::Quaterniond q(values[4], values[5], values[6], values[7]);
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > kPoseLogQuaternionTolerance) {
      throw fail("quaternion (" + std::string(fields[4]) + ", " + std::string(fields[5]) + ", " +
                 std::string(fields[6]) + ", " + std::string(fields[7]) + ") has norm " + std::to_string(norm) +
                 ", not 1");
    }
    s.orientation = q.normalized();
    if (fields[8] == "1") {
      s.pressed = true;
    } else if (fields[8] == "0") {
      s.pressed = false;
    } else {
      throw fail("column pressed: " + quoted(fields[8]) + " is not 0 or 1");
    }
    if (station_column) {
      int station = 0;
      const std::string_view f = fields[station_column];
      auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), station);
      if (f.empty() || ptr != f.data() + f.size() || ec != std::errc() || station < 1 || station > kMaxStation) {
        throw fail("column station: " + quoted(f) + " is not a station 1.." + std::to_string(kMaxStation));
      }
      s.station = station;
    }
    if (force_column) {
      const std::string_view f = fields[force_column];
      float force = 0;
      auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), force);
      if (f.empty() || ptr != f.data() + f.size() || ec != std::errc() || !(force >= 0.0f && force <= 1.0f)) {
        throw fail("column force: " + quoted(f) + " is not a number from 0 to 1");
      }
      s.force = force;
      s.status |= pose_status::kForce;
    }
    if (s.t_s < previous_t) {
      throw fail("time goes backwards: " + std::string(fields[0]) + " s after " + std::to_string(previous_t) + " s");
    }
    previous_t = s.t_s;
    samples.push_back(s);
    if (lines) lines->push_back(line_number);
  }
  return samples;
}

std::vector<PoseSample> read_pose_log(const std::filesystem::path& path, std::vector<std::uint64_t>* lines) {
  const io::MappedFile file(path);
  const auto bytes = file.bytes();
  return parse_pose_log(std::string_view(bytes.data(), bytes.size()), path, lines);
}

std::string format_pose_log(std::span<const PoseSample> samples, const PoseLogWriteOptions& options) {
  bool any_other_station = false, any_force = false;
  for (const PoseSample& s : samples) {
    any_other_station |= s.station != 1;
    any_force |= s.force != 0.0f || (s.status & pose_status::kForce) != 0;
  }
  if (options.station_column == OptionalColumn::never && any_other_station) {
    throw InvalidInput("pose log: samples of stations other than 1 need the station column");
  }
  const bool with_station = wants_column(options.station_column, any_other_station, "station");
  const bool with_force = wants_column(options.force_column, any_force, "force");
  std::string out = header(with_station, with_force);
  out.reserve(out.size() + samples.size() * 96);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    check_writable(samples[i], i);
    if (i > 0 && samples[i].t_s < samples[i - 1].t_s) {
      throw InvalidInput("pose log: sample " + std::to_string(i) + " is earlier than the one before");
    }
    format_line(out, samples[i], with_station, with_force);
  }
  return out;
}

void write_pose_log(std::span<const PoseSample> samples, const std::filesystem::path& path,
                    const PoseLogWriteOptions& options) {
  const std::string text = format_pose_log(samples, options);
  io::write_file_atomically(path, text);
}

PoseLogRecorder::PoseLogRecorder(const std::filesystem::path& path, bool with_station_column,
                                 OptionalColumn force_column)
    : file_(std::make_unique<io::AtomicFile>(path)),
      with_station_column_(with_station_column),
      force_column_(force_column),
      with_force_column_(force_column == OptionalColumn::always) {}

void PoseLogRecorder::write_header() {
  if (header_written_) return;
  file_->write(header(with_station_column_, with_force_column_));
  header_written_ = true;
}

PoseLogRecorder::~PoseLogRecorder() = default;

void PoseLogRecorder::append(const PoseSample& sample) {
  check_writable(sample, count_);
  if (!with_station_column_ && sample.station != 1) {
    throw InvalidInput("pose log recorder: a station " + std::to_string(sample.station) +
                       " sample needs the station column");
  }
  if (!header_written_ && force_column_ == OptionalColumn::automatic)
    with_force_column_ = (sample.status & pose_status::kForce) != 0 || sample.force != 0.0f;
  if (!with_force_column_ && sample.force != 0.0f) {
    throw InvalidInput("pose log recorder: a sample with force needs the force column");
  }
  if (count_ > 0 && sample.t_s < last_t_s_) {
    throw InvalidInput("pose log recorder: sample " + std::to_string(count_) + " at " +
                       std::to_string(sample.t_s) + " s is earlier than the one before");
  }
  write_header();
  line_.clear();
  format_line(line_, sample, with_station_column_, with_force_column_);
  file_->write(line_);
  last_t_s_ = sample.t_s;
  ++count_;
}

void PoseLogRecorder::commit() {
  write_header();
  file_->commit();
}

}  // namespace scanpaint::tracking
