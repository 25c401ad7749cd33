#pragma once
// The VRPN wire protocol (../shared/specs/vrpn.md, magic "vrpn: ver. 07.38"), shared by the client
// (vrpn_source.h) and the test server (vrpn_emulator.h). Encoders append to a std::string; the decoder is
// pure bytes in, events out, with no I/O, so that it can be fuzzed (fuzz/targets/vrpn.cpp).
//
// Framing: every message is a 24-byte header (big-endian: length = 24 + payload, time seconds,
// microseconds, sender ID, type ID, sequence) and its payload padded with zeros to a multiple of 8 (the
// padding is not in the length). IDs are the sender's own numbering: StreamDecoder keeps the peer's sender
// and type tables from its descriptions (types -1 and -2) and reports user messages by name.
//
// Choices made here where VRPN itself would drop the link or trust the peer:
// - A TCP stream has no sync marks. A header that cannot be right (length outside 24..64000, microseconds
//   outside 0..999999, a type at or below -2000, a user type or sender never described, a tracker or
//   button message whose length is not its exact size) loses synchronization instead of dropping the link;
//   the decoder then scans forward byte by byte and resumes only at a header that passes stricter checks
//   (described sender and type, length <= 2048, a payload that decodes) followed by another plausible
//   header. Skipped bytes, resyncs and rejected payloads are counted.
// - A message cut short swallows the head of the next. When the bytes after a message are already buffered,
//   are no header, and a header starts inside the message, the message is refused and decoding resumes at
//   that header. A message is never held back for what follows it (latency), so a cut whose successor has
//   not arrived yet passes with its tail made of the next message's first bytes: the Pos_Quat checks refuse
//   it unless only bytes of the quaternion's w (the last field) were replaced and the norm stays within 1%
//   of 1, so such a report's orientation can be off by up to about 1% (position and sensor intact). A TCP
//   stream does not cut messages; only a faulty server would.
// - A Pos_Quat must carry finite values, a sensor 0..65535, and a quaternion whose norm is within 1% of 1
//   (it is normalized); otherwise it is counted as malformed (a zero quaternion: a sensor out of sight).
// - A cookie whose major version ("vrpn: ver. 07.") differs, or whose log digit is not '0'..'3', is a fatal
//   error(); a different minor version is a warning().

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace scanpaint::tracking::vrpn {

inline constexpr std::size_t kCookieBytes = 24;
inline constexpr std::string_view kMagic = "vrpn: ver. 07.38";
//! What must match in the peer's cookie (up to its major version's '.').
inline constexpr std::string_view kMagicMajor = "vrpn: ver. 07.";
inline constexpr std::size_t kHeaderBytes = 24;
inline constexpr std::size_t kAlign = 8;
inline constexpr std::size_t kMaxTcpMessageBytes = 64000;
inline constexpr std::size_t kMaxUdpDatagramBytes = 1472;
//! A name description's payload (length word + name + NUL) is at most this long.
inline constexpr std::size_t kMaxNamePayloadBytes = 100;
inline constexpr std::uint16_t kDefaultPort = 3883;
inline constexpr std::size_t kMaxButtons = 256;

namespace system_type {
inline constexpr std::int32_t sender_description = -1;
inline constexpr std::int32_t type_description = -2;
inline constexpr std::int32_t udp_description = -3;
inline constexpr std::int32_t log_description = -4;
inline constexpr std::int32_t disconnect = -5;
//! Types at or below this are errors.
inline constexpr std::int32_t error_limit = -2000;
}  // namespace system_type

namespace type_name {
inline constexpr std::string_view pos_quat = "vrpn_Tracker Pos_Quat";
inline constexpr std::string_view velocity = "vrpn_Tracker Velocity";
inline constexpr std::string_view acceleration = "vrpn_Tracker Acceleration";
inline constexpr std::string_view to_room = "vrpn_Tracker To_Room";
inline constexpr std::string_view unit_to_sensor = "vrpn_Tracker Unit_To_Sensor";
inline constexpr std::string_view workspace = "vrpn_Tracker Workspace";
inline constexpr std::string_view button_change = "vrpn_Button Change";
inline constexpr std::string_view button_states = "vrpn_Button States";
inline constexpr std::string_view ping = "vrpn_Base ping_message";
inline constexpr std::string_view pong = "vrpn_Base pong_message";
inline constexpr std::string_view text = "vrpn_Base text_message";
}  // namespace type_name

inline constexpr std::string_view kControlSender = "VRPN Control";

inline constexpr std::size_t padded(std::size_t n) { return (n + kAlign - 1) / kAlign * kAlign; }

//! A message's time: seconds and microseconds since the Unix epoch on the sender's clock.
struct TimeValue {
  std::int32_t seconds = 0;
  std::int32_t microseconds = 0;
  std::int64_t total_microseconds() const { return std::int64_t{seconds} * 1'000'000 + microseconds; }
  double to_seconds() const { return static_cast<double>(total_microseconds()) * 1e-6; }
  bool operator==(const TimeValue&) const = default;
};
//! The system clock now, as a server stamps its messages.
TimeValue now();

struct MessageHeader {
  std::uint32_t length = kHeaderBytes;  //!< header + payload, without padding
  TimeValue time;
  std::int32_t sender = 0;
  std::int32_t type = 0;
  std::uint32_t sequence = 0;
};

//! The 24-byte cookie: magic, two spaces, the log mode asked of the peer ('0'..'3'), five NULs.
std::string encode_cookie(char log_mode = '0');

struct CookieCheck {
  bool ok = false;
  std::string message;  //!< why it was refused, or a warning about a different minor version
};
//! Checks a peer's 24 bytes (fewer: refused).
CookieCheck check_cookie(std::string_view cookie);

//! Appends one message: header (length from payload), payload, zero padding. Throws InvalidInput when the
//! message would exceed kMaxTcpMessageBytes.
void encode_message(std::string& out, TimeValue time, std::int32_t sender, std::int32_t type, std::string_view payload,
                    std::uint32_t sequence = 0);
//! Sender (-1) or type (-2) description of `id`: int32 strlen + 1, name, NUL. Throws InvalidInput for a name
//! that is empty, holds a NUL or is longer than 95 characters.
void encode_description(std::string& out, std::int32_t kind, std::int32_t id, std::string_view name, TimeValue time);
//! UDP description (-3): the header's sender field carries the port; the payload is the dotted IP and NUL.
void encode_udp_description(std::string& out, std::string_view ip, std::uint16_t port, TimeValue time);

//! One sensor's report. Quaternion as the wire has it: x, y, z, w.
struct PosQuat {
  std::int32_t sensor = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  //!< metres
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};
inline constexpr std::size_t kPosQuatPayloadBytes = 64;
inline constexpr std::size_t kButtonChangePayloadBytes = 8;

std::string pos_quat_payload(const PosQuat& report);
std::string button_change_payload(std::int32_t button, bool pressed);
std::string button_states_payload(const std::vector<bool>& pressed);
//! severity 0 normal, 1 warning, 2 error.
std::string text_payload(std::uint32_t severity, std::string_view text);

//! nullopt when the payload is not exactly 64 bytes, holds a non-finite value, a sensor outside 0..65535,
//! or a quaternion whose norm is not within 1% of 1. The orientation is normalized.
std::optional<PosQuat> decode_pos_quat(std::string_view payload);
struct ButtonChange {
  std::int32_t button = 0;
  bool pressed = false;
};
//! nullopt unless 8 bytes, button 0..255 and state 0 or 1.
std::optional<ButtonChange> decode_button_change(std::string_view payload);
//! nullopt unless n is 0..256, the payload is exactly 4 + 4n bytes and every state is 0 or 1.
std::optional<std::vector<bool>> decode_button_states(std::string_view payload);
//! A sender or type description's name; nullopt unless int32 L = payload size - 4, 2 <= L <= 96, and the
//! name ends at its NUL (none inside).
std::optional<std::string> decode_description(std::string_view payload);
//! The NUL-terminated text after severity and level; nullopt when malformed.
std::optional<std::string> decode_text(std::string_view payload);

//! What the decoder reports, by the peer's names.
struct Event {
  enum class Kind {
    pos_quat,       //!< pose
    button_change,  //!< button
    button_states,  //!< states
    ping,
    pong,
    text,         //!< text
    udp_description,  //!< text = the IP, udp_port
    other,        //!< a described user type this decoder does not interpret (velocity, analog, ...)
  };
  Kind kind = Kind::other;
  std::string sender;  //!< the peer's name for the message's sender
  std::string type;    //!< the peer's name for its type (empty for system messages)
  TimeValue time;
  PosQuat pose;
  ButtonChange button;
  std::vector<bool> states;
  std::string text;
  std::uint16_t udp_port = 0;
};

struct DecoderCounters {
  std::uint64_t messages = 0;         //!< framed and accepted (system messages included)
  std::uint64_t bytes_discarded = 0;  //!< skipped while looking for a header
  std::uint64_t resyncs = 0;          //!< times synchronization was lost
  std::uint64_t malformed = 0;        //!< framed messages whose payload was refused (also truncated tails)
  std::uint64_t undescribed = 0;      //!< user messages whose sender or type was never described (UDP only)
};

//! Decodes one side of a connection: the peer's cookie, then its messages (a TCP stream, or UDP datagrams
//! after the cookie has been seen on TCP). Keeps the peer's sender and type tables.
class StreamDecoder {
 public:
  //! expect_cookie = false starts straight at the messages (for UDP datagrams, or tests).
  explicit StreamDecoder(bool expect_cookie = true);

  //! Appends the events that the bytes complete (with what was buffered before). After error() nothing more
  //! is decoded.
  void feed(std::string_view bytes, std::vector<Event>& out);
  //! One UDP datagram: messages back to back, nothing carried over. A malformed message ends the datagram;
  //! undescribed ones are skipped (counted).
  void feed_datagram(std::string_view datagram, std::vector<Event>& out);
  //! The connection ended: bytes still buffered are a truncated message (counted malformed, discarded).
  void finish();
  //! Forgets everything but the counters (a new connection).
  void reset(bool expect_cookie = true);

  bool cookie_seen() const { return !expect_cookie_; }
  //! A fatal problem (a refused cookie); the link must be dropped.
  const std::optional<std::string>& error() const { return error_; }
  //! A different minor version in the cookie, or empty.
  const std::string& warning() const { return warning_; }
  const DecoderCounters& counters() const { return counters_; }
  bool synchronized() const { return synced_; }
  std::size_t buffered() const { return buffer_.size() - read_; }
  //! The peer's name for its sender or type ID, or nullptr.
  const std::string* sender_name(std::int32_t id) const;
  const std::string* type_name(std::int32_t id) const;

 private:
  enum class Check { ok, need_more, bad };
  static MessageHeader read_header(const char* p);
  Check header_plausible(const MessageHeader& h, bool strict) const;
  //! Decodes a whole message; false when its payload is refused.
  bool decode(const MessageHeader& h, std::string_view payload, std::vector<Event>& out, bool strict);
  void compact();

  bool expect_cookie_;
  bool synced_ = true;
  std::string buffer_;
  std::size_t read_ = 0;
  std::unordered_map<std::int32_t, std::string> senders_;
  std::unordered_map<std::int32_t, std::string> types_;
  std::optional<std::string> error_;
  std::string warning_;
  DecoderCounters counters_;
};

//! The expected payload size of a type by its name, when fixed; nullopt otherwise.
std::optional<std::size_t> fixed_payload_bytes(std::string_view type);

//! The UDP "lob" a default VRPN client sends to a server's port: "<ip> <tcp port>" and a NUL.
std::string encode_lob(std::string_view ip, std::uint16_t port);
struct Lob {
  std::string host;
  std::uint16_t port = 0;
};
//! nullopt unless "<host> <port>" with a host of letters, digits and '.', a port 1024..65535, and an
//! optional NUL ending it.
std::optional<Lob> decode_lob(std::string_view datagram);

}  // namespace scanpaint::tracking::vrpn
