// libFuzzer target: the VRPN decoder (vrpn_protocol.h). Byte 0 chooses the mode: bit 0 set, the stream
// starts with the peer's cookie; bits 1-4, the size of the reads (1..16 bytes, or the whole stream at once
// when 0) a second decoder is fed in; the rest is the TCP stream from a server. The same bytes also go
// through the datagram decoder (after a fixed set of descriptions), the payload decoders, the cookie check and
// the lob parser.
// Findings: a crash or sanitizer report, an event that breaks the decoder's promises (a non-finite pose, a
// quaternion not of unit length, a sensor or button out of range, a name longer than VRPN allows), counters
// that cannot be (more bytes skipped than given), bytes left buffered after finish(), or a decoded payload
// whose re-encoding decodes differently.

#include <cmath>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "tracking/vrpn_protocol.h"

namespace vr = scanpaint::tracking::vrpn;

namespace {

void check_events(const std::vector<vr::Event>& events) {
  for (const vr::Event& e : events) {
    FUZZ_EXPECT(e.sender.size() <= 95 && e.type.size() <= 95);
    FUZZ_EXPECT(e.time.microseconds >= 0 && e.time.microseconds <= 999'999);
    switch (e.kind) {
      case vr::Event::Kind::pos_quat: {
        FUZZ_EXPECT(e.pose.sensor >= 0 && e.pose.sensor <= 65535);
        FUZZ_EXPECT(e.pose.position.allFinite() && e.pose.orientation.coeffs().allFinite());
        FUZZ_EXPECT(std::abs(e.pose.orientation.norm() - 1.0) < 1e-9);
        const auto again = vr::decode_pos_quat(vr::pos_quat_payload(e.pose));
        FUZZ_EXPECT(again && again->position == e.pose.position && again->sensor == e.pose.sensor);
        FUZZ_EXPECT((again->orientation.coeffs() - e.pose.orientation.coeffs()).norm() < 1e-12);
        break;
      }
      case vr::Event::Kind::button_change:
        FUZZ_EXPECT(e.button.button >= 0 && e.button.button < static_cast<int>(vr::kMaxButtons));
        break;
      case vr::Event::Kind::button_states: {
        FUZZ_EXPECT(e.states.size() <= vr::kMaxButtons);
        FUZZ_EXPECT(vr::decode_button_states(vr::button_states_payload(e.states)) == e.states);
        break;
      }
      case vr::Event::Kind::text:
        FUZZ_EXPECT(e.text.size() <= 1024 && e.text.find('\0') == std::string::npos);
        break;
      default:
        break;
    }
  }
}

void check_decoder(vr::StreamDecoder& decoder, std::size_t given) {
  const vr::DecoderCounters& c = decoder.counters();
  FUZZ_EXPECT(c.bytes_discarded <= given);
  FUZZ_EXPECT(c.messages <= given / vr::kHeaderBytes);
  decoder.finish();
  FUZZ_EXPECT(decoder.buffered() == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool cookie = data[0] & 1u;
  const std::size_t chunk = (data[0] >> 1) & 0x0Fu;
  const std::string_view stream = scanpaint::fuzz::as_text(data + 1, size - 1);

  vr::StreamDecoder whole(cookie);
  std::vector<vr::Event> events;
  whole.feed(stream, events);
  check_events(events);
  if (whole.error()) FUZZ_EXPECT(events.empty() && cookie);
  check_decoder(whole, stream.size());

  // The same stream in reads as a socket delivers them. The events may differ from the whole stream's (a
  // message is checked against the header after it only when that has arrived), but not the promises.
  vr::StreamDecoder pieces(cookie);
  std::vector<vr::Event> pieced;
  const std::size_t step = chunk == 0 ? stream.size() + 1 : chunk;
  for (std::size_t at = 0; at < stream.size(); at += step) pieces.feed(stream.substr(at, step), pieced);
  check_events(pieced);
  check_decoder(pieces, stream.size());

  // As one UDP datagram, after the descriptions a server would have sent on TCP.
  vr::StreamDecoder udp(false);
  std::string setup;
  vr::encode_description(setup, vr::system_type::sender_description, 0, "Tracker0", {});
  vr::encode_description(setup, vr::system_type::sender_description, 1, "Button0", {});
  vr::encode_description(setup, vr::system_type::type_description, 0, vr::type_name::pos_quat, {});
  vr::encode_description(setup, vr::system_type::type_description, 1, vr::type_name::button_change, {});
  vr::encode_description(setup, vr::system_type::type_description, 2, vr::type_name::button_states, {});
  std::vector<vr::Event> datagram_events;
  udp.feed(setup, datagram_events);
  FUZZ_EXPECT(datagram_events.empty() && udp.counters().messages == 5);
  udp.feed_datagram(stream.substr(0, vr::kMaxUdpDatagramBytes), datagram_events);
  check_events(datagram_events);

  // The pieces on their own.
  if (auto pose = vr::decode_pos_quat(stream)) {
    vr::Event e;
    e.kind = vr::Event::Kind::pos_quat;
    e.pose = *pose;
    check_events({e});
  }
  if (auto change = vr::decode_button_change(stream)) FUZZ_EXPECT(change->button >= 0 && change->button < 256);
  if (auto states = vr::decode_button_states(stream)) FUZZ_EXPECT(stream.size() == 4 + 4 * states->size());
  if (auto name = vr::decode_description(stream)) {
    FUZZ_EXPECT(!name->empty() && name->size() <= 95 && name->find('\0') == std::string::npos);
    std::string again;
    vr::encode_description(again, vr::system_type::sender_description, 0, *name, {});
    FUZZ_EXPECT(again.substr(vr::kHeaderBytes, stream.size()) == stream);
  }
  if (auto text = vr::decode_text(stream)) FUZZ_EXPECT(text->size() <= 1024);
  (void)vr::check_cookie(stream);
  if (auto lob = vr::decode_lob(stream)) {
    FUZZ_EXPECT(lob->port >= 1024 && !lob->host.empty());
    FUZZ_EXPECT(vr::decode_lob(vr::encode_lob(lob->host, lob->port)).has_value());
  }
  return 0;
}
