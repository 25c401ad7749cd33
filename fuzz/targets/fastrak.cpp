// libFuzzer target: the Fastrak serial stream (RecordParser), status records, the command scanner and
// parameter parsing. Byte 0 chooses the output list and format; the rest is the stream from the device.
// Findings: a crash, a record that breaks decode_record's promises (station without a list, a non-finite or
// implausible value), counters that disagree with the records, or a result that depends on how the stream
// was split into reads.

#include <cmath>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "tracking/fastrak_protocol.h"

namespace fk = scanpaint::tracking::fastrak;

namespace {

const std::vector<std::vector<int>>& lists() {
  static const std::vector<std::vector<int>> all{
      fk::default_output_list(), fk::driver_output_list(),
      {fk::item::position, fk::item::x_cosines, fk::item::y_cosines, fk::item::z_cosines, fk::item::space,
       fk::item::crlf}};
  return all;
}

bool finite(const std::optional<Eigen::Vector3d>& v) { return !v || v->allFinite(); }

// Stations 1 and 2 have output lists in the parsers below; decode_record alone accepts any of 1..4.
void check_record(const fk::Record& r, int max_station = 2) {
  FUZZ_EXPECT(r.station >= 1 && r.station <= max_station);
  FUZZ_EXPECT(finite(r.position) && finite(r.euler_deg) && finite(r.x_cosines) && finite(r.y_cosines) &&
              finite(r.z_cosines));
  if (r.quaternion) FUZZ_EXPECT(r.quaternion->allFinite() && std::abs(r.quaternion->norm() - 1.0) < 0.05);
  if (const auto q = fk::record_orientation(r)) FUZZ_EXPECT(q->coeffs().allFinite());
}

bool same(const fk::Record& a, const fk::Record& b) {
  return a.station == b.station && a.error_code == b.error_code && a.position == b.position &&
         a.euler_deg == b.euler_deg && a.quaternion == b.quaternion && a.x_cosines == b.x_cosines &&
         a.stylus_pressed == b.stylus_pressed;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto& list = lists()[(data[0] / 2) % lists().size()];
  const fk::Format format = (data[0] & 1) ? fk::Format::binary : fk::Format::ascii;
  const std::string_view stream = scanpaint::fuzz::as_text(data + 1, size - 1);

  fk::RecordParser whole(format);
  whole.set_output_list(1, list);
  whole.set_output_list(2, fk::driver_output_list());
  std::vector<fk::Record> records;
  whole.feed(stream, records);
  FUZZ_EXPECT(whole.counters().records == records.size());
  FUZZ_EXPECT(whole.counters().bytes_discarded <= stream.size());
  for (const auto& r : records) check_record(r);

  // The same stream in reads of 1..16 bytes, as a serial port delivers it.
  fk::RecordParser pieces(format);
  pieces.set_output_list(1, list);
  pieces.set_output_list(2, fk::driver_output_list());
  std::vector<fk::Record> pieced;
  const std::size_t chunk = 1 + data[0] % 16;
  for (std::size_t at = 0; at < stream.size(); at += chunk) pieces.feed(stream.substr(at, chunk), pieced);
  FUZZ_EXPECT(pieced.size() == records.size());
  for (std::size_t i = 0; i < records.size(); ++i) FUZZ_EXPECT(same(records[i], pieced[i]));

  if (stream.size() >= fk::record_bytes(list, format)) {
    if (auto r = fk::decode_record(stream.substr(0, fk::record_bytes(list, format)), list, format))
      check_record(*r, fk::kMaxStations);
  }

  std::size_t consumed = 0;
  if (auto status = fk::find_status_record(stream, &consumed)) {
    FUZZ_EXPECT(consumed <= stream.size());
    FUZZ_EXPECT(status->station >= 1 && status->station <= fk::kMaxStations);
  }

  fk::CommandScanner scanner;
  std::vector<fk::Command> commands;
  scanner.feed(stream, commands);
  for (const auto& c : commands) {
    if (auto values = fk::parse_parameters(c.parameters)) {
      for (double v : *values) FUZZ_EXPECT(!std::isnan(v));
    }
  }
  return 0;
}
