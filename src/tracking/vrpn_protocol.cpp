#include "tracking/vrpn_protocol.h"

#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>

#include "core/errors.h"

namespace scanpaint::tracking::vrpn {
// Big-endian fields, named apart from other files' helpers (sources of one target share unity batches).
namespace wire {

void put_u32(std::string& out, std::uint32_t v) {
  const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                         static_cast<char>(v)};
  out.append(bytes, 4);
}
void put_i32(std::string& out, std::int32_t v) { put_u32(out, static_cast<std::uint32_t>(v)); }
void put_f64(std::string& out, double v) {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  put_u32(out, static_cast<std::uint32_t>(bits >> 32));
  put_u32(out, static_cast<std::uint32_t>(bits & 0xFFFFFFFFu));
}
std::uint32_t get_u32(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return (std::uint32_t{u[0]} << 24) | (std::uint32_t{u[1]} << 16) | (std::uint32_t{u[2]} << 8) | std::uint32_t{u[3]};
}
std::int32_t get_i32(const char* p) { return static_cast<std::int32_t>(get_u32(p)); }
double get_f64(const char* p) {
  const std::uint64_t bits = (std::uint64_t{get_u32(p)} << 32) | get_u32(p + 4);
  return std::bit_cast<double>(bits);
}

}  // namespace wire

TimeValue now() {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  TimeValue t;
  // Seconds go out as 32 bits (the protocol's limit, 2038 for signed readers).
  t.seconds = static_cast<std::int32_t>(static_cast<std::uint32_t>(static_cast<std::uint64_t>(us / 1'000'000)));
  t.microseconds = static_cast<std::int32_t>(us % 1'000'000);
  return t;
}

std::string encode_cookie(char log_mode) {
  std::string cookie(kMagic);
  cookie += "  ";
  cookie += log_mode;
  cookie.append(5, '\0');
  return cookie;
}

CookieCheck check_cookie(std::string_view cookie) {
  CookieCheck check;
  if (cookie.size() < kCookieBytes) {
    check.message = "the server's greeting is " + std::to_string(cookie.size()) + " bytes, not 24";
    return check;
  }
  auto printable = [](std::string_view s) {
    std::string out;
    for (char c : s) out += (c >= 0x20 && c < 0x7F) ? c : '?';
    return out;
  };
  if (cookie.substr(0, kMagicMajor.size()) != kMagicMajor) {
    check.message = "the peer does not speak VRPN " + std::string(kMagicMajor.substr(11)) + "x: its greeting is '" +
                    printable(cookie.substr(0, kMagic.size())) + "', scanpaint speaks '" + std::string(kMagic) + "'";
    return check;
  }
  const char log_mode = cookie[18];
  if (log_mode < '0' || log_mode > '3') {
    check.message = "the peer's greeting asks for log mode '" + printable(cookie.substr(18, 1)) + "' (not 0..3)";
    return check;
  }
  check.ok = true;
  if (cookie.substr(0, kMagic.size()) != kMagic) {
    check.message = "the peer speaks '" + printable(cookie.substr(0, kMagic.size())) + "', scanpaint '" +
                    std::string(kMagic) + "' (a different minor version; carrying on)";
  }
  return check;
}

void encode_message(std::string& out, TimeValue time, std::int32_t sender, std::int32_t type, std::string_view payload,
                    std::uint32_t sequence) {
  const std::size_t length = kHeaderBytes + payload.size();
  if (length > kMaxTcpMessageBytes) {
    throw InvalidInput("vrpn: a message of " + std::to_string(length) + " bytes exceeds the " +
                       std::to_string(kMaxTcpMessageBytes) + "-byte limit");
  }
  wire::put_u32(out, static_cast<std::uint32_t>(length));
  wire::put_u32(out, static_cast<std::uint32_t>(time.seconds));
  wire::put_i32(out, time.microseconds);
  wire::put_i32(out, sender);
  wire::put_i32(out, type);
  wire::put_u32(out, sequence);
  out.append(payload);
  out.append(padded(payload.size()) - payload.size(), '\0');
}

void encode_description(std::string& out, std::int32_t kind, std::int32_t id, std::string_view name, TimeValue time) {
  if (name.empty() || name.find('\0') != std::string_view::npos || name.size() + 5 > kMaxNamePayloadBytes) {
    throw InvalidInput("vrpn: the name '" + std::string(name.substr(0, 120)) +
                       "' must be 1..95 characters without NUL");
  }
  std::string payload;
  wire::put_i32(payload, static_cast<std::int32_t>(name.size() + 1));
  payload.append(name);
  payload += '\0';
  encode_message(out, time, id, kind, payload);
}

void encode_udp_description(std::string& out, std::string_view ip, std::uint16_t port, TimeValue time) {
  std::string payload(ip);
  payload += '\0';
  encode_message(out, time, port, system_type::udp_description, payload);
}

std::string pos_quat_payload(const PosQuat& r) {
  std::string p;
  p.reserve(kPosQuatPayloadBytes);
  wire::put_i32(p, r.sensor);
  wire::put_i32(p, r.sensor);  // VRPN writes the sensor twice (the second word aligns the doubles)
  for (int i = 0; i < 3; ++i) wire::put_f64(p, r.position[i]);
  wire::put_f64(p, r.orientation.x());
  wire::put_f64(p, r.orientation.y());
  wire::put_f64(p, r.orientation.z());
  wire::put_f64(p, r.orientation.w());
  return p;
}

std::string button_change_payload(std::int32_t button, bool pressed) {
  std::string p;
  wire::put_i32(p, button);
  wire::put_i32(p, pressed ? 1 : 0);
  return p;
}

std::string button_states_payload(const std::vector<bool>& pressed) {
  if (pressed.size() > kMaxButtons) throw InvalidInput("vrpn: more than 256 buttons");
  std::string p;
  wire::put_i32(p, static_cast<std::int32_t>(pressed.size()));
  for (bool b : pressed) wire::put_i32(p, b ? 1 : 0);
  return p;
}

std::string text_payload(std::uint32_t severity, std::string_view text) {
  std::string p;
  wire::put_u32(p, severity);
  wire::put_u32(p, 0);
  p.append(text.substr(0, 1024));
  p += '\0';
  return p;
}

std::optional<PosQuat> decode_pos_quat(std::string_view payload) {
  if (payload.size() != kPosQuatPayloadBytes) return std::nullopt;
  const char* p = payload.data();
  PosQuat r;
  r.sensor = wire::get_i32(p);
  if (r.sensor < 0 || r.sensor > 65535) return std::nullopt;
  for (int i = 0; i < 3; ++i) r.position[i] = wire::get_f64(p + 8 + 8 * i);
  const double x = wire::get_f64(p + 32), y = wire::get_f64(p + 40), z = wire::get_f64(p + 48), w = wire::get_f64(p + 56);
  if (!r.position.allFinite() || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(w)) {
    return std::nullopt;
  }
  const Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= 0.01)) return std::nullopt;
  r.orientation = q.normalized();
  return r;
}

std::optional<ButtonChange> decode_button_change(std::string_view payload) {
  if (payload.size() != kButtonChangePayloadBytes) return std::nullopt;
  ButtonChange c;
  c.button = wire::get_i32(payload.data());
  const std::int32_t state = wire::get_i32(payload.data() + 4);
  if (c.button < 0 || c.button >= static_cast<std::int32_t>(kMaxButtons) || (state != 0 && state != 1)) return std::nullopt;
  c.pressed = state == 1;
  return c;
}

std::optional<std::vector<bool>> decode_button_states(std::string_view payload) {
  if (payload.size() < 4) return std::nullopt;
  const std::int32_t n = wire::get_i32(payload.data());
  if (n < 0 || n > static_cast<std::int32_t>(kMaxButtons)) return std::nullopt;
  if (payload.size() != 4 + 4 * static_cast<std::size_t>(n)) return std::nullopt;
  std::vector<bool> states(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::int32_t s = wire::get_i32(payload.data() + 4 + 4 * i);
    if (s != 0 && s != 1) return std::nullopt;
    states[i] = s == 1;
  }
  return states;
}

std::optional<std::string> decode_description(std::string_view payload) {
  if (payload.size() < 6 || payload.size() > kMaxNamePayloadBytes) return std::nullopt;
  const std::int32_t length = wire::get_i32(payload.data());
  if (length < 2 || static_cast<std::size_t>(length) != payload.size() - 4) return std::nullopt;
  const std::string_view name = payload.substr(4, static_cast<std::size_t>(length) - 1);
  if (payload.back() != '\0' || name.find('\0') != std::string_view::npos) return std::nullopt;
  return std::string(name);
}

std::optional<std::string> decode_text(std::string_view payload) {
  if (payload.size() < 9 || payload.size() > 8 + 1025) return std::nullopt;
  if (wire::get_u32(payload.data()) > 2) return std::nullopt;
  const std::string_view rest = payload.substr(8);
  const std::size_t nul = rest.find('\0');
  if (nul == std::string_view::npos) return std::nullopt;
  return std::string(rest.substr(0, nul));
}

std::optional<std::size_t> fixed_payload_bytes(std::string_view type) {
  static const std::unordered_map<std::string_view, std::size_t> sizes{
      {type_name::pos_quat, 64},
      {type_name::velocity, 72},
      {type_name::acceleration, 72},
      {type_name::to_room, 56},
      {type_name::unit_to_sensor, 64},
      {type_name::workspace, 48},
      {type_name::button_change, 8},
      {type_name::ping, 0},
      {type_name::pong, 0},
      {"vrpn_Tracker Request_Tracker_To_Room", 0},
      {"vrpn_Tracker Request_Unit_To_Sensor", 0},
      {"vrpn_Tracker Request_Tracker_Workspace", 0},
      {"vrpn_Tracker set_update_rate", 8},
      {"vrpn_Tracker Reset_Origin", 0},
  };
  const auto it = sizes.find(type);
  if (it == sizes.end()) return std::nullopt;
  return it->second;
}

StreamDecoder::StreamDecoder(bool expect_cookie) : expect_cookie_(expect_cookie) {}

void StreamDecoder::reset(bool expect_cookie) {
  expect_cookie_ = expect_cookie;
  synced_ = true;
  buffer_.clear();
  read_ = 0;
  senders_.clear();
  types_.clear();
  error_.reset();
  warning_.clear();
}

const std::string* StreamDecoder::sender_name(std::int32_t id) const {
  const auto it = senders_.find(id);
  return it == senders_.end() ? nullptr : &it->second;
}

const std::string* StreamDecoder::type_name(std::int32_t id) const {
  const auto it = types_.find(id);
  return it == types_.end() ? nullptr : &it->second;
}

MessageHeader StreamDecoder::read_header(const char* p) {
  MessageHeader h;
  h.length = wire::get_u32(p);
  h.time.seconds = wire::get_i32(p + 4);
  h.time.microseconds = wire::get_i32(p + 8);
  h.sender = wire::get_i32(p + 12);
  h.type = wire::get_i32(p + 16);
  h.sequence = wire::get_u32(p + 20);
  return h;
}

StreamDecoder::Check StreamDecoder::header_plausible(const MessageHeader& h, bool strict) const {
  if (h.length < kHeaderBytes || h.length > (strict ? 2048u : kMaxTcpMessageBytes)) return Check::bad;
  if (h.time.microseconds < 0 || h.time.microseconds > 999'999) return Check::bad;
  const std::size_t payload = h.length - kHeaderBytes;
  if (h.type < 0) {
    switch (h.type) {
      case system_type::sender_description:
      case system_type::type_description:
        return h.sender >= 0 && h.sender <= 65535 && payload >= 6 && payload <= kMaxNamePayloadBytes ? Check::ok : Check::bad;
      case system_type::udp_description:
        return h.sender >= 0 && h.sender <= 65535 && payload >= 2 && payload <= 256 ? Check::ok : Check::bad;
      // A resync lands on descriptions and user messages only.
      case system_type::log_description:
        return payload >= 10 && payload <= 8192 && !strict ? Check::ok : Check::bad;
      case system_type::disconnect:
        return payload == 0 && !strict ? Check::ok : Check::bad;
      default:
        // VRPN ignores other system types above -2000; a resync does not land on one.
        return h.type > system_type::error_limit && !strict ? Check::ok : Check::bad;
    }
  }
  const std::string* type = type_name(h.type);
  if (!type || !sender_name(h.sender)) return Check::bad;
  if (const auto fixed = fixed_payload_bytes(*type)) return *fixed == payload ? Check::ok : Check::bad;
  if (*type == type_name::button_states) {
    return payload >= 4 && payload <= 4 + 4 * kMaxButtons && payload % 4 == 0 ? Check::ok : Check::bad;
  }
  return Check::ok;
}

bool StreamDecoder::decode(const MessageHeader& h, std::string_view payload, std::vector<Event>& out, bool strict) {
  Event e;
  e.time = h.time;
  switch (h.type) {
    case system_type::sender_description:
    case system_type::type_description: {
      auto name = decode_description(payload);
      if (!name) return false;
      if (strict) {
        for (char c : *name) {
          if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) return false;
        }
      }
      (h.type == system_type::sender_description ? senders_ : types_)[h.sender] = std::move(*name);
      return true;
    }
    case system_type::udp_description: {
      const std::size_t nul = payload.find('\0');
      if (nul == std::string_view::npos || nul == 0) return false;
      e.kind = Event::Kind::udp_description;
      e.text = std::string(payload.substr(0, nul));
      e.udp_port = static_cast<std::uint16_t>(h.sender);
      out.push_back(std::move(e));
      return true;
    }
    case system_type::disconnect:
      senders_.clear();
      types_.clear();
      return true;
    default:
      break;
  }
  if (h.type < 0) return true;  // the log description and unknown system messages: nothing to do
  const std::string* type = type_name(h.type);
  const std::string* sender = sender_name(h.sender);
  if (!type || !sender) return false;
  e.sender = *sender;
  e.type = *type;
  if (*type == type_name::pos_quat) {
    auto pose = decode_pos_quat(payload);
    // The second word repeats the sensor; other servers may write 0, so only a resync insists on it.
    if (!pose || (strict && wire::get_i32(payload.data() + 4) != pose->sensor)) return false;
    e.kind = Event::Kind::pos_quat;
    e.pose = *pose;
  } else if (*type == type_name::button_change) {
    auto change = decode_button_change(payload);
    if (!change) return false;
    e.kind = Event::Kind::button_change;
    e.button = *change;
  } else if (*type == type_name::button_states) {
    auto states = decode_button_states(payload);
    if (!states) return false;
    e.kind = Event::Kind::button_states;
    e.states = std::move(*states);
  } else if (*type == type_name::ping) {
    e.kind = Event::Kind::ping;
  } else if (*type == type_name::pong) {
    e.kind = Event::Kind::pong;
  } else if (*type == type_name::text) {
    auto text = decode_text(payload);
    if (!text) return false;
    e.kind = Event::Kind::text;
    e.text = std::move(*text);
  } else {
    e.kind = Event::Kind::other;
  }
  out.push_back(std::move(e));
  return true;
}

void StreamDecoder::compact() {
  if (read_ == buffer_.size()) {
    buffer_.clear();
    read_ = 0;
  } else if (read_ > 4096 && read_ * 2 > buffer_.size()) {
    buffer_.erase(0, read_);
    read_ = 0;
  }
}

void StreamDecoder::feed(std::string_view bytes, std::vector<Event>& out) {
  if (error_) return;
  buffer_.append(bytes);
  while (true) {
    const std::size_t available = buffer_.size() - read_;
    const char* p = buffer_.data() + read_;
    if (expect_cookie_) {
      if (available < kCookieBytes) break;
      const CookieCheck check = check_cookie(std::string_view(p, kCookieBytes));
      if (!check.ok) {
        error_ = check.message;
        buffer_.clear();
        read_ = 0;
        return;
      }
      warning_ = check.message;
      expect_cookie_ = false;
      read_ += kCookieBytes;
      continue;
    }
    if (available < kHeaderBytes) break;
    const MessageHeader h = read_header(p);
    if (synced_) {
      if (header_plausible(h, false) != Check::ok) {
        synced_ = false;
        ++counters_.resyncs;
        continue;  // scanned from this very byte on, strictly
      }
      const std::size_t whole = kHeaderBytes + padded(h.length - kHeaderBytes);
      if (available < whole) break;
      const std::string_view payload(p + kHeaderBytes, h.length - kHeaderBytes);
      // A message cut short swallows the head of the next one: when what follows it is already here and is
      // no header, but a header starts inside this message, this one is refused and decoding resumes there.
      if (available >= whole + kHeaderBytes && header_plausible(read_header(p + whole), false) != Check::ok) {
        std::size_t inner = 1;
        while (inner < whole && !(available - inner >= kHeaderBytes && header_plausible(read_header(p + inner), true) == Check::ok)) {
          ++inner;
        }
        if (inner < whole) {
          read_ += inner;
          counters_.bytes_discarded += inner;
          ++counters_.malformed;
          ++counters_.resyncs;
          synced_ = false;
          continue;
        }
      }
      read_ += whole;
      if (decode(h, payload, out, false)) {
        ++counters_.messages;
      } else {
        ++counters_.malformed;
      }
      continue;
    }
    // Not synchronized: accept a header here only if it passes the strict checks, its payload decodes and
    // another plausible header follows it; otherwise skip one byte.
    if (header_plausible(h, true) == Check::ok) {
      const std::size_t whole = kHeaderBytes + padded(h.length - kHeaderBytes);
      if (available < whole + kHeaderBytes) break;  // wait for the message and the next header
      const MessageHeader next = read_header(p + whole);
      if (header_plausible(next, false) == Check::ok) {
        // Only a description that decodes changes the tables, and then it is accepted.
        std::vector<Event> candidate;
        if (decode(h, std::string_view(p + kHeaderBytes, h.length - kHeaderBytes), candidate, true)) {
          read_ += whole;
          synced_ = true;
          ++counters_.messages;
          for (auto& e : candidate) out.push_back(std::move(e));
          continue;
        }
      }
    }
    ++read_;
    ++counters_.bytes_discarded;
  }
  compact();
}

void StreamDecoder::feed_datagram(std::string_view datagram, std::vector<Event>& out) {
  if (error_) return;
  std::size_t at = 0;
  while (datagram.size() - at >= kHeaderBytes) {
    const MessageHeader h = read_header(datagram.data() + at);
    if (h.length < kHeaderBytes || h.length > kMaxUdpDatagramBytes) {
      ++counters_.malformed;
      return;
    }
    const std::size_t whole = kHeaderBytes + padded(h.length - kHeaderBytes);
    // The last message of a datagram may omit its padding.
    if (datagram.size() - at < h.length) {
      ++counters_.malformed;
      return;
    }
    const std::string_view payload = datagram.substr(at + kHeaderBytes, h.length - kHeaderBytes);
    at = std::min(datagram.size(), at + whole);
    if (h.type >= 0 && (!type_name(h.type) || !sender_name(h.sender))) {
      ++counters_.undescribed;
      continue;
    }
    if (header_plausible(h, false) != Check::ok || !decode(h, payload, out, false)) {
      ++counters_.malformed;
      return;
    }
    ++counters_.messages;
  }
  if (at != datagram.size()) ++counters_.malformed;
}

void StreamDecoder::finish() {
  const std::size_t left = buffer_.size() - read_;
  if (left > 0) {
    ++counters_.malformed;
    counters_.bytes_discarded += left;
  }
  buffer_.clear();
  read_ = 0;
}

std::string encode_lob(std::string_view ip, std::uint16_t port) {
  std::string out(ip);
  out += ' ';
  out += std::to_string(port);
  out += '\0';
  return out;
}

std::optional<Lob> decode_lob(std::string_view datagram) {
  const std::size_t nul = datagram.find('\0');
  if (nul != std::string_view::npos) {
    if (nul + 1 != datagram.size()) return std::nullopt;
    datagram = datagram.substr(0, nul);
  }
  const std::size_t space = datagram.find(' ');
  if (space == std::string_view::npos || space == 0 || space > 255) return std::nullopt;
  const std::string_view host = datagram.substr(0, space);
  const std::string_view port = datagram.substr(space + 1);
  for (char c : host) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.';
    if (!ok) return std::nullopt;
  }
  if (port.empty() || port.size() > 5) return std::nullopt;
  unsigned value = 0;
  const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (ec != std::errc() || ptr != port.data() + port.size() || value < 1024 || value > 65535) return std::nullopt;
  return Lob{std::string(host), static_cast<std::uint16_t>(value)};
}

}  // namespace scanpaint::tracking::vrpn
