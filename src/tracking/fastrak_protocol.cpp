#include "tracking/fastrak_protocol.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "core/errors.h"

namespace scanpaint::tracking::fastrak {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
constexpr double kMaxAbsPosition = 1000.0;

int value_count(int it) {
  switch (it) {
    case item::position:
    case item::euler:
    case item::x_cosines:
    case item::y_cosines:
    case item::z_cosines:
      return 3;
    case item::quaternion:
      return 4;
    default:
      return 0;
  }
}

// Quaternion and direction-cosine components are below 1 in magnitude: they get four decimals.
bool unit_range_item(int it) { return it == item::quaternion || (it >= item::x_cosines && it <= item::z_cosines); }

void append_ascii_value(double v, bool unit_range, std::string& out) {
  if (!std::isfinite(v)) throw InvalidInput("fastrak record: a value is not finite");
  char digits[32];
  const double magnitude = std::abs(v);
  const int n = unit_range ? std::snprintf(digits, sizeof digits, "%6.4f", magnitude)
                           : std::snprintf(digits, sizeof digits, "%6.2f", magnitude);
  if (n != 6) {
    throw InvalidInput("fastrak record: value " + std::to_string(v) + " does not fit its 7-character ASCII field");
  }
  // A value that rounds to zero is written without a minus sign, as the device does.
  const bool negative = v < 0 && std::strspn(digits, "0. ") != 6;
  out += negative ? '-' : ' ';
  out.append(digits, 6);
}

void append_float(double v, std::string& out) {
  if (!std::isfinite(v)) throw InvalidInput("fastrak record: a value is not finite");
  const auto bits = std::bit_cast<std::uint32_t>(static_cast<float>(v));
  for (int i = 0; i < 4; ++i) out += static_cast<char>((bits >> (8 * i)) & 0xFFu);
}

bool parse_ascii_value(std::string_view field, double& value) {
  std::size_t i = 0;
  while (i < field.size() && field[i] == ' ') ++i;
  bool negative = false;
  if (i < field.size() && (field[i] == '-' || field[i] == '+')) {
    negative = field[i] == '-';
    ++i;
    while (i < field.size() && field[i] == ' ') ++i;
  }
  const std::string_view number = field.substr(i);
  if (number.empty()) return false;
  for (char c : number) {
    if (!((c >= '0' && c <= '9') || c == '.')) return false;
  }
  double v = 0;
  auto [ptr, ec] = std::from_chars(number.data(), number.data() + number.size(), v);
  if (ec != std::errc() || ptr != number.data() + number.size()) return false;
  value = negative ? -v : v;
  return true;
}

double read_float(std::string_view bytes) {
  std::uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  return static_cast<double>(std::bit_cast<float>(bits));
}

bool valid_error_code(char c) { return c == ' ' || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }

bool plausible(int it, const double* v) {
  for (int i = 0; i < value_count(it); ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  switch (it) {
    case item::position:
      return std::abs(v[0]) < kMaxAbsPosition && std::abs(v[1]) < kMaxAbsPosition && std::abs(v[2]) < kMaxAbsPosition;
    case item::euler:
      return std::abs(v[0]) <= 180.5 && std::abs(v[1]) <= 90.5 && std::abs(v[2]) <= 180.5;
    case item::x_cosines:
    case item::y_cosines:
    case item::z_cosines: {
      const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      return std::abs(norm - 1.0) < 0.05;
    }
    case item::quaternion: {
      const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
      return std::abs(norm - 1.0) < 0.05;
    }
    default:
      return true;
  }
}

const double* values_of(const Record& r, int it, double* scratch) {
  auto copy3 = [&](const std::optional<Eigen::Vector3d>& v) -> const double* {
    if (!v) return nullptr;
    for (int i = 0; i < 3; ++i) scratch[i] = (*v)[i];
    return scratch;
  };
  switch (it) {
    case item::position:
      return copy3(r.position);
    case item::euler:
      return copy3(r.euler_deg);
    case item::x_cosines:
      return copy3(r.x_cosines);
    case item::y_cosines:
      return copy3(r.y_cosines);
    case item::z_cosines:
      return copy3(r.z_cosines);
    case item::quaternion:
      if (!r.quaternion) return nullptr;
      for (int i = 0; i < 4; ++i) scratch[i] = (*r.quaternion)[i];
      return scratch;
    default:
      return nullptr;
  }
}

void store_values(Record& r, int it, const double* v) {
  switch (it) {
    case item::position:
      r.position = Eigen::Vector3d(v[0], v[1], v[2]);
      break;
    case item::euler:
      r.euler_deg = Eigen::Vector3d(v[0], v[1], v[2]);
      break;
    case item::x_cosines:
      r.x_cosines = Eigen::Vector3d(v[0], v[1], v[2]);
      break;
    case item::y_cosines:
      r.y_cosines = Eigen::Vector3d(v[0], v[1], v[2]);
      break;
    case item::z_cosines:
      r.z_cosines = Eigen::Vector3d(v[0], v[1], v[2]);
      break;
    case item::quaternion:
      r.quaternion = Eigen::Vector4d(v[0], v[1], v[2], v[3]);
      break;
    default:
      break;
  }
}

std::string format_parameter(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e9) return std::to_string(static_cast<long long>(v));
  char text[48];
  std::snprintf(text, sizeof text, "%.4f", v);
  return text;
}

}  // namespace

bool is_supported_item(int it) {
  switch (it) {
    case item::space:
    case item::crlf:
    case item::position:
    case item::euler:
    case item::x_cosines:
    case item::y_cosines:
    case item::z_cosines:
    case item::quaternion:
    case item::stylus:
      return true;
    default:
      return false;
  }
}

std::size_t item_bytes(int it, Format format) {
  switch (it) {
    case item::space:
      return 1;
    case item::crlf:
    case item::stylus:
      return 2;
    default: {
      const auto per_value = format == Format::ascii ? kAsciiValueChars : std::size_t{4};
      return per_value * static_cast<std::size_t>(value_count(it));
    }
  }
}

std::size_t record_bytes(std::span<const int> items, Format format) {
  std::size_t n = kHeaderBytes;
  for (int it : items) n += item_bytes(it, format);
  return n;
}

void validate_output_list(std::span<const int> items) {
  if (items.empty()) throw InvalidInput("fastrak output list is empty");
  std::vector<int> seen;
  for (int it : items) {
    if (!is_supported_item(it)) throw InvalidInput("fastrak output list: item " + std::to_string(it) + " is not supported");
    if (it != item::space && it != item::crlf) {
      if (std::find(seen.begin(), seen.end(), it) != seen.end()) {
        throw InvalidInput("fastrak output list: item " + std::to_string(it) + " is repeated");
      }
      seen.push_back(it);
    }
  }
  if (items.back() != item::crlf) throw InvalidInput("fastrak output list must end with item 1 (CR LF)");
}

Eigen::Quaterniond quaternion_from_euler_deg(const Eigen::Vector3d& aer) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(aer[0] / kDegPerRad, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(aer[1] / kDegPerRad, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(aer[2] / kDegPerRad, Eigen::Vector3d::UnitX());
  return q.normalized();
}

Eigen::Vector3d euler_deg_from_quaternion(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  const double elevation = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  double azimuth = 0;
  double roll = 0;
  if (std::abs(r(2, 0)) < 1.0 - 1e-12) {
    azimuth = std::atan2(r(1, 0), r(0, 0));
    roll = std::atan2(r(2, 1), r(2, 2));
  } else {
    // Gimbal lock: only azimuth - roll (or + roll) is defined; put it all in the azimuth.
    azimuth = std::atan2(-r(0, 1), r(1, 1));
  }
  return Eigen::Vector3d(azimuth, elevation, roll) * kDegPerRad;
}

std::optional<Eigen::Quaterniond> record_orientation(const Record& r) {
  if (r.quaternion) {
    const Eigen::Vector4d& q = *r.quaternion;
    return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  }
  if (r.euler_deg) return quaternion_from_euler_deg(*r.euler_deg);
  if (r.x_cosines && r.y_cosines) {
    Eigen::Matrix3d m;
    m.col(0) = r.x_cosines->normalized();
    m.col(1) = r.y_cosines->normalized();
    m.col(2) = r.z_cosines ? r.z_cosines->normalized() : Eigen::Vector3d(m.col(0).cross(m.col(1)));
    // Re-orthonormalize: quantized cosines are not exactly a rotation.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d rot = svd.matrixU() * svd.matrixV().transpose();
    if (rot.determinant() < 0) return std::nullopt;
    return Eigen::Quaterniond(rot).normalized();
  }
  return std::nullopt;
}

void set_record_orientation(Record& r, const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond n = q.normalized();
  const Eigen::Matrix3d m = n.toRotationMatrix();
  r.quaternion = Eigen::Vector4d(n.w(), n.x(), n.y(), n.z());
  r.euler_deg = euler_deg_from_quaternion(n);
  r.x_cosines = m.col(0);
  r.y_cosines = m.col(1);
  r.z_cosines = m.col(2);
}

void encode_record(const Record& r, std::span<const int> items, Format format, std::string& out) {
  validate_output_list(items);
  if (r.station < 1 || r.station > kMaxStations) {
    throw InvalidInput("fastrak record: station " + std::to_string(r.station) + " is not 1..4");
  }
  if (!valid_error_code(r.error_code)) throw InvalidInput("fastrak record: error code must be a space or a letter");
  const std::size_t start = out.size();
  out += '0';
  out += static_cast<char>('0' + r.station);
  out += r.error_code;
  for (int it : items) {
    if (it == item::space) {
      out += ' ';
    } else if (it == item::crlf) {
      out += "\r\n";
    } else if (it == item::stylus) {
      if (!r.stylus_pressed) {
        out.resize(start);
        throw InvalidInput("fastrak record: the output list has the stylus switch, the record has none");
      }
      out += ' ';
      out += *r.stylus_pressed ? '1' : '0';
    } else {
      double scratch[4];
      const double* v = values_of(r, it, scratch);
      if (!v) {
        out.resize(start);
        throw InvalidInput("fastrak record: the output list has item " + std::to_string(it) + ", the record lacks it");
      }
      try {
        for (int i = 0; i < value_count(it); ++i) {
          if (format == Format::ascii) {
            append_ascii_value(v[i], unit_range_item(it), out);
          } else {
            append_float(v[i], out);
          }
        }
      } catch (...) {
        out.resize(start);
        throw;
      }
    }
  }
}

std::optional<Record> decode_record(std::string_view bytes, std::span<const int> items, Format format) {
  if (bytes.size() != record_bytes(items, format)) return std::nullopt;
  if (bytes[0] != '0' || bytes[1] < '1' || bytes[1] > '0' + kMaxStations || !valid_error_code(bytes[2])) {
    return std::nullopt;
  }
  Record r;
  r.station = bytes[1] - '0';
  r.error_code = bytes[2];
  std::size_t pos = kHeaderBytes;
  for (int it : items) {
    const std::size_t n = item_bytes(it, format);
    const std::string_view field = bytes.substr(pos, n);
    pos += n;
    if (it == item::space) {
      if (field[0] != ' ') return std::nullopt;
    } else if (it == item::crlf) {
      if (field != "\r\n") return std::nullopt;
    } else if (it == item::stylus) {
      if (field[0] < 0x20 || field[0] > 0x7e || (field[1] != '0' && field[1] != '1')) return std::nullopt;
      r.stylus_pressed = field[1] == '1';
    } else {
      double v[4] = {0, 0, 0, 0};
      const int count = value_count(it);
      for (int i = 0; i < count; ++i) {
        if (format == Format::ascii) {
          if (!parse_ascii_value(field.substr(static_cast<std::size_t>(i) * kAsciiValueChars, kAsciiValueChars), v[i])) {
            return std::nullopt;
          }
        } else {
          v[i] = read_float(field.substr(static_cast<std::size_t>(i) * 4, 4));
        }
      }
      if (!plausible(it, v)) return std::nullopt;
      store_values(r, it, v);
    }
  }
  return r;
}

RecordParser::RecordParser(Format format) : format_(format) {}

void RecordParser::set_output_list(int station, std::vector<int> items) {
  if (station < 1 || station > kMaxStations) {
    throw InvalidInput("fastrak: station " + std::to_string(station) + " is not 1..4");
  }
  validate_output_list(items);
  lists_[station - 1] = std::move(items);
}

void RecordParser::clear_output_lists() {
  for (auto& list : lists_) list.clear();
}

void RecordParser::set_format(Format format) { format_ = format; }

void RecordParser::reset() {
  buffer_.clear();
  synced_ = false;
}

void RecordParser::feed(std::string_view bytes, std::vector<Record>& out) {
  buffer_.append(bytes.data(), bytes.size());
  std::size_t pos = 0;
  while (buffer_.size() - pos >= kHeaderBytes) {
    const char* p = buffer_.data() + pos;
    const int station = p[1] - '0';
    const bool header = p[0] == '0' && station >= 1 && station <= kMaxStations && !lists_[station - 1].empty() &&
                        valid_error_code(p[2]);
    if (header) {
      const auto& list = lists_[station - 1];
      const std::size_t size = record_bytes(list, format_);
      // A plausible header with its body still in flight: wait for it rather than skip a real record.
      if (buffer_.size() - pos < size) break;
      if (auto record = decode_record(std::string_view(p, size), list, format_)) {
        out.push_back(*record);
        ++counters_.records;
        synced_ = true;
        pos += size;
        continue;
      }
      ++counters_.rejected;
    }
    if (synced_) {
      ++counters_.resyncs;
      synced_ = false;
    }
    // Skip to the next possible record start.
    const std::size_t next = buffer_.find('0', pos + 1);
    const std::size_t stop = next == std::string::npos ? buffer_.size() : next;
    counters_.bytes_discarded += stop - pos;
    pos = stop;
  }
  buffer_.erase(0, pos);
}

std::string encode_status_record(const StatusRecord& s) {
  char head[16];
  std::snprintf(head, sizeof head, "2%dS%03X000", std::clamp(s.station, 1, kMaxStations), s.flags & 0xFFFu);
  std::string out = head;
  out += "      ";
  std::string version = s.version.substr(0, 6);
  out += std::string(6 - version.size(), ' ') + version;
  std::string id = s.identification.substr(0, 32);
  out += id + std::string(32 - id.size(), ' ');
  out += "\r\n";
  return out;
}

std::optional<StatusRecord> find_status_record(std::string_view text, std::size_t* consumed_to) {
  for (std::size_t i = 0; i + kStatusRecordBytes <= text.size(); ++i) {
    if (text[i] != '2' || text[i + 1] < '1' || text[i + 1] > '0' + kMaxStations || text[i + 2] != 'S') continue;
    const std::string_view rec = text.substr(i, kStatusRecordBytes);
    if (rec.substr(kStatusRecordBytes - 2) != "\r\n") continue;
    unsigned flags = 0;
    auto [ptr, ec] = std::from_chars(rec.data() + 3, rec.data() + 6, flags, 16);
    if (ec != std::errc() || ptr != rec.data() + 6) continue;
    StatusRecord s;
    s.station = text[i + 1] - '0';
    s.flags = flags;
    auto trimmed = [](std::string_view v) {
      while (!v.empty() && v.front() == ' ') v.remove_prefix(1);
      while (!v.empty() && v.back() == ' ') v.remove_suffix(1);
      return std::string(v);
    };
    s.version = trimmed(rec.substr(15, 6));
    s.identification = trimmed(rec.substr(21, 32));
    if (consumed_to) *consumed_to = i + kStatusRecordBytes;
    return s;
  }
  return std::nullopt;
}

bool is_immediate_command(char c) {
  switch (c) {
    case 'P':
    case 'C':
    case 'c':
    case 'U':
    case 'u':
    case 'F':
    case 'f':
    case 'S':
    case 'W':
    case kReinitialize:
      return true;
    default:
      return false;
  }
}

void CommandScanner::feed(std::string_view bytes, std::vector<Command>& out) {
  constexpr std::size_t kMaxParameters = 256;
  for (char c : bytes) {
    if (in_command_) {
      if (c == '\r' || c == '\n') {
        out.push_back(std::move(pending_));
        pending_ = {};
        in_command_ = false;
      } else if (pending_.parameters.size() < kMaxParameters) {
        pending_.parameters += c;
      } else {
        // A runaway line is noise, not a command.
        pending_ = {};
        in_command_ = false;
      }
      continue;
    }
    if (is_immediate_command(c)) {
      out.push_back(Command{c, {}});
    } else if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z')) {
      in_command_ = true;
      pending_ = Command{c, {}};
    }
  }
}

std::optional<std::vector<double>> parse_parameters(std::string_view text) {
  std::vector<double> values;
  auto trim = [](std::string_view v) {
    while (!v.empty() && v.front() == ' ') v.remove_prefix(1);
    while (!v.empty() && v.back() == ' ') v.remove_suffix(1);
    return v;
  };
  text = trim(text);
  if (text.empty()) return values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string_view field = trim(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (!field.empty() && field.front() == '+') field.remove_prefix(1);
    double v = 0;
    auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
    if (field.empty() || ec != std::errc() || ptr != field.data() + field.size() || !std::isfinite(v)) {
      return std::nullopt;
    }
    values.push_back(v);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return values;
}

std::string station_command(char letter, int station, std::span<const double> values) {
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) about "," + std::string temporaries.
  std::string out(1, letter);
  out += std::to_string(station);
  for (double v : values) {
    out += ',';
    out += format_parameter(v);
  }
  return out;
}

std::string output_list_command(int station, std::span<const int> items) {
  std::string out(1, 'O');
  out += std::to_string(station);
  for (int it : items) {
    out += ',';
    out += std::to_string(it);
  }
  return out;
}

}  // namespace scanpaint::tracking::fastrak
