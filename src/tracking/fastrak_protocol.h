#pragma once
// The Polhemus FASTRAK wire protocol, shared by the driver (fastrak_source.h) and the virtual device
// (virtual_fastrak.h) so that both make the same choices; see ../shared/specs/fastrak.md.
//
// Choices made here where the spec says "check" or is silent:
// - ASCII values are 7 characters, a sign ('-' or a space) first: positions and Euler angles with three
//   digits and two decimals ("-012.34"), direction cosines and quaternion components with one digit and four
//   decimals (" 0.7071"). The parser reads any 7-character decimal, so it accepts both.
// - The stylus switch (item 16) is two bytes in both formats: a printable byte, then '0' or '1'.
// - The status record ('S') is always ASCII: "2<st>S", 3 hex digits of flags (bit 0 binary, bit 1 cm, bit 2
//   compensation, bit 3 continuous), 3 characters of self-test error, 6 blanks, a 6-character software
//   version, a 32-character system identification, CR LF (55 bytes).
// - Commands that take parameters (everything but P C c U u F f S W and Ctrl-Y) end at CR or LF.
// - Extended-precision items (52, 54, 61) and the timestamp and frame-count items are not supported.
// - An output list must end with item 1 (CR LF): the parser resynchronizes on it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace scanpaint::tracking::fastrak {

enum class Format { ascii, binary };

namespace item {
inline constexpr int space = 0;
inline constexpr int crlf = 1;
inline constexpr int position = 2;
inline constexpr int euler = 4;  // azimuth, elevation, roll in degrees
inline constexpr int x_cosines = 5;
inline constexpr int y_cosines = 6;
inline constexpr int z_cosines = 7;
inline constexpr int quaternion = 11;  // w, x, y, z
inline constexpr int stylus = 16;
}  // namespace item

inline constexpr int kMaxStations = 4;
inline constexpr char kReinitialize = 0x19;  // Ctrl-Y
inline constexpr std::size_t kHeaderBytes = 3;
inline constexpr std::size_t kAsciiValueChars = 7;
inline constexpr std::size_t kStatusRecordBytes = 55;

//! The device's power-up output list: position, Euler angles, CR LF (the 47-byte ASCII record).
inline const std::vector<int>& default_output_list() {
  static const std::vector<int> list{item::position, item::euler, item::crlf};
  return list;
}
//! What the driver asks for by default: position, quaternion (no Euler singularity), stylus switch, CR LF.
inline const std::vector<int>& driver_output_list() {
  static const std::vector<int> list{item::position, item::quaternion, item::stylus, item::crlf};
  return list;
}

bool is_supported_item(int item);
//! Bytes one item takes in a record.
std::size_t item_bytes(int item, Format format);
//! Header plus items.
std::size_t record_bytes(std::span<const int> items, Format format);
//! Throws InvalidInput when the list is empty, holds an unsupported or repeated data item, or does not end
//! with item 1 (CR LF).
void validate_output_list(std::span<const int> items);

//! One data record (type '0'); an item the output list lacks is empty.
struct Record {
  int station = 1;
  //! The header's third byte: a space when all is well, else a letter (an error or warning code).
  char error_code = ' ';
  std::optional<Eigen::Vector3d> position;
  std::optional<Eigen::Vector3d> euler_deg;  //!< azimuth, elevation, roll
  std::optional<Eigen::Vector3d> x_cosines;
  std::optional<Eigen::Vector3d> y_cosines;
  std::optional<Eigen::Vector3d> z_cosines;
  std::optional<Eigen::Vector4d> quaternion;  //!< w, x, y, z
  std::optional<bool> stylus_pressed;
};

//! R = Rz(azimuth) · Ry(elevation) · Rx(roll), angles in degrees.
Eigen::Quaterniond quaternion_from_euler_deg(const Eigen::Vector3d& azimuth_elevation_roll_deg);
//! The inverse of quaternion_from_euler_deg, elevation in [-90, 90].
Eigen::Vector3d euler_deg_from_quaternion(const Eigen::Quaterniond& q);
//! The record's sensor-to-tracker rotation, from the quaternion, else the Euler angles, else the direction
//! cosines (5, 6, 7 are the sensor's x, y, z axes in tracker coordinates: the columns of R); nullopt when
//! the record carries no orientation.
std::optional<Eigen::Quaterniond> record_orientation(const Record& record);
//! Fills every orientation item (Euler, cosines, quaternion) from one rotation.
void set_record_orientation(Record& record, const Eigen::Quaterniond& q);

//! Appends a record as the device sends it. Throws InvalidInput for an invalid list, a value the list needs
//! that the record lacks, a non-finite value, or an ASCII value outside its field (|v| >= 1000 or 10).
void encode_record(const Record& record, std::span<const int> items, Format format, std::string& out);

//! Decodes exactly one record of the given list at the start of bytes (which must be record_bytes long);
//! nullopt when anything is malformed: header, a field, a value out of its physical range, the CR LF.
std::optional<Record> decode_record(std::string_view bytes, std::span<const int> items, Format format);

struct ParserCounters {
  std::uint64_t records = 0;
  //! Bytes skipped while looking for a record start (garbage, partial records, status records).
  std::uint64_t bytes_discarded = 0;
  //! Times the parser lost synchronization after having had it.
  std::uint64_t resyncs = 0;
  //! Records whose header was plausible but whose body was not.
  std::uint64_t rejected = 0;
};

//! Splits a byte stream into records. Stations without an output list are not accepted. After garbage or a
//! partial record it scans forward, accepting a record only where a plausible header ('0', a configured
//! station, a space or letter) starts a body that decodes whole, CR LF included.
class RecordParser {
 public:
  explicit RecordParser(Format format = Format::ascii);
  //! Throws as validate_output_list, or InvalidInput for a station outside 1..4.
  void set_output_list(int station, std::vector<int> items);
  void clear_output_lists();
  void set_format(Format format);
  Format format() const { return format_; }
  //! Appends each complete record in bytes (and in what was buffered before) to out.
  void feed(std::string_view bytes, std::vector<Record>& out);
  //! Forgets buffered bytes and synchronization (after a reconnect); counters are kept.
  void reset();
  const ParserCounters& counters() const { return counters_; }

 private:
  Format format_;
  std::vector<int> lists_[kMaxStations];
  std::string buffer_;
  bool synced_ = false;
  ParserCounters counters_;
};

struct StatusRecord {
  int station = 1;
  unsigned flags = 0;  //!< bit 0 binary, bit 1 cm, bit 2 compensation, bit 3 continuous
  std::string version;
  std::string identification;
  bool binary() const { return flags & 1u; }
  bool centimetres() const { return flags & 2u; }
  bool continuous() const { return flags & 8u; }
};

std::string encode_status_record(const StatusRecord& status);
//! Finds the first complete status record in text; nullopt when none is there (yet).
//! consumed_to, when given, is set to the index just past it.
std::optional<StatusRecord> find_status_record(std::string_view text, std::size_t* consumed_to = nullptr);

//! A command as the device's command interpreter sees it: the letter, and the parameter text up to CR/LF.
struct Command {
  char letter = 0;
  std::string parameters;
};

//! True for the commands that take no parameters and act at once (P C c U u F f S W Ctrl-Y).
bool is_immediate_command(char letter);

//! Splits the host's bytes into commands; stray CR/LF and unknown bytes between commands are ignored.
class CommandScanner {
 public:
  void feed(std::string_view bytes, std::vector<Command>& out);

 private:
  bool in_command_ = false;
  Command pending_;
};

//! "l<st>,1": the parameter list of a station command split at commas; nullopt if a field is not a number.
std::optional<std::vector<double>> parse_parameters(std::string_view parameters);

//! Command text as the driver sends it (parameters rounded to 4 decimals), without the line ending.
std::string station_command(char letter, int station, std::span<const double> values = {});
std::string output_list_command(int station, std::span<const int> items);

}  // namespace scanpaint::tracking::fastrak
