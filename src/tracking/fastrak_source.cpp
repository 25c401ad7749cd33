#include "tracking/fastrak_source.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/errors.h"
#include "tracking/serial_port.h"

namespace scanpaint::tracking {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr milliseconds kWriteTimeout{500};
constexpr milliseconds kReadSlice{50};
constexpr milliseconds kDrainQuiet{60};
constexpr milliseconds kDrainMax{1000};

bool contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

std::string reason(int error) { return error ? std::strerror(error) : "end of file"; }

}  // namespace

void validate_fastrak_config(const FastrakConfig& c) {
  if (c.stations.empty()) throw InvalidInput("fastrak: no stations configured");
  for (int st : c.stations) {
    if (st < 1 || st > fastrak::kMaxStations) throw InvalidInput("fastrak: station " + std::to_string(st) + " is not 1..4");
    if (std::count(c.stations.begin(), c.stations.end(), st) > 1) {
      throw InvalidInput("fastrak: station " + std::to_string(st) + " listed twice");
    }
  }
  if (c.stylus_station < 1 || c.stylus_station > fastrak::kMaxStations) {
    throw InvalidInput("fastrak: stylus station " + std::to_string(c.stylus_station) + " is not 1..4");
  }
  fastrak::validate_output_list(c.output_list);
  if (!contains(c.output_list, fastrak::item::position)) {
    throw InvalidInput("fastrak: the output list needs item 2 (position)");
  }
  const bool orientation = contains(c.output_list, fastrak::item::quaternion) ||
                           contains(c.output_list, fastrak::item::euler) ||
                           (contains(c.output_list, fastrak::item::x_cosines) &&
                            contains(c.output_list, fastrak::item::y_cosines));
  if (!orientation) throw InvalidInput("fastrak: the output list needs an orientation (item 11, 4, or 5 and 6)");
  if (c.units != LengthUnit::in && c.units != LengthUnit::cm) {
    throw InvalidInput("fastrak: units must be in or cm, not " + std::string(to_string(c.units)));
  }
  if (!(c.poll_rate_hz > 0) || !std::isfinite(c.poll_rate_hz)) {
    throw InvalidInput("fastrak: poll rate must be positive, not " + std::to_string(c.poll_rate_hz));
  }
  if (c.tip_offset && !c.tip_offset->allFinite()) throw InvalidInput("fastrak: tip offset is not finite");
  if (!c.hemisphere.allFinite() || c.hemisphere.norm() == 0) throw InvalidInput("fastrak: hemisphere must be a direction");
  if (c.reconnect_initial.count() <= 0 || c.reconnect_max < c.reconnect_initial) {
    throw InvalidInput("fastrak: reconnect back-off must be positive and initial <= max");
  }
  baud_constant(c.baud);
}

std::optional<PoseSample> sample_from_record(const fastrak::Record& record, int stylus_station) {
  if (!record.position) return std::nullopt;
  const auto q = fastrak::record_orientation(record);
  if (!q) return std::nullopt;
  PoseSample s;
  s.station = record.station;
  s.position = *record.position;
  s.orientation = *q;
  s.pressed = record.station == stylus_station && record.stylus_pressed.value_or(false);
  s.status = record.error_code == ' ' ? 0u : static_cast<std::uint32_t>(static_cast<unsigned char>(record.error_code));
  return s;
}

FastrakSource::FastrakSource(FastrakConfig config)
    : PoseSource(config.queue_capacity), config_(std::move(config)), parser_(config_.format) {
  validate_fastrak_config(config_);
}

FastrakSource::~FastrakSource() { stop(); }

std::chrono::nanoseconds FastrakSource::estimated_device_latency() const {
  const double bytes = static_cast<double>(fastrak::record_bytes(config_.output_list, config_.format)) *
                       static_cast<double>(config_.stations.size());
  const double wire_s = bytes * 10.0 / config_.baud;
  return std::chrono::nanoseconds(4'000'000) + std::chrono::nanoseconds(static_cast<long long>(wire_s * 1e9));
}

fastrak::ParserCounters FastrakSource::parser_counters() const {
  std::lock_guard lock(parser_mutex_);
  return parser_.counters();
}

void FastrakSource::sync_parser_counters() {
  const fastrak::ParserCounters c = parser_counters();
  counters_.bytes_discarded.store(c.bytes_discarded);
  counters_.resyncs.store(c.resyncs);
  counters_.malformed.store(c.rejected);
}

void FastrakSource::publish_records(std::vector<fastrak::Record>& records, Clock::time_point received) {
  for (const fastrak::Record& r : records) {
    auto sample = sample_from_record(r, config_.stylus_station);
    if (!sample) {
      counters_.malformed.fetch_add(1);
      continue;
    }
    sample->received = received;
    sample->t_s = seconds_since_start(received);
    if (sample->status) counters_.device_errors.fetch_add(1);
    publish(*sample);
  }
  records.clear();
}

FastrakSource::Outcome FastrakSource::initialize(SerialPort& port, std::stop_token stop, std::string& message) {
  int error = 0;
  auto send = [&](const std::string& command) -> Outcome {
    const auto r = port.write_all(command + config_.line_ending, kWriteTimeout, &error);
    if (r == SerialPort::Result::closed) {
      message = "write failed: " + reason(error);
      return Outcome::disconnected;
    }
    if (r == SerialPort::Result::timeout) {
      message = "the device does not take commands (write timed out)";
      return Outcome::disconnected;
    }
    if (config_.command_pause.count() > 0 && !sleep_for(stop, config_.command_pause)) return Outcome::stopped;
    return stop.stop_requested() ? Outcome::stopped : Outcome::ok;
  };
  auto await_status = [&](fastrak::StatusRecord& status) -> Outcome {
    std::string text;
    const auto deadline = Clock::now() + config_.response_timeout;
    while (true) {
      if (auto s = fastrak::find_status_record(text)) {
        status = *s;
        return Outcome::ok;
      }
      if (stop.stop_requested()) return Outcome::stopped;
      if (Clock::now() > deadline) {
        message = "no status record from the device within " + std::to_string(config_.response_timeout.count()) +
                  " ms (is it on, at " + std::to_string(config_.baud) + " baud?)";
        return Outcome::disconnected;
      }
      if (port.read_some(text, kReadSlice, &error) == SerialPort::Result::closed) {
        message = "read failed: " + reason(error);
        return Outcome::disconnected;
      }
    }
  };
  Outcome o = send("c");
  if (o != Outcome::ok) return o;
  // Whatever the device was streaming must end before its status record can be found.
  {
    std::string junk;
    const auto give_up = Clock::now() + kDrainMax;
    while (Clock::now() < give_up) {
      junk.clear();
      const auto r = port.read_some(junk, kDrainQuiet, &error);
      if (r == SerialPort::Result::closed) {
        message = "read failed: " + reason(error);
        return Outcome::disconnected;
      }
      if (r == SerialPort::Result::timeout) break;
      if (stop.stop_requested()) return Outcome::stopped;
    }
  }
  fastrak::StatusRecord status;
  if ((o = send("S")) != Outcome::ok) return o;
  if ((o = await_status(status)) != Outcome::ok) return o;

  for (int st = 1; st <= fastrak::kMaxStations; ++st) {
    if (!contains(config_.stations, st)) {
      if ((o = send(fastrak::station_command('l', st, std::vector<double>{0}))) != Outcome::ok) return o;
      continue;
    }
    const double h[3] = {config_.hemisphere.x(), config_.hemisphere.y(), config_.hemisphere.z()};
    for (const std::string& command :
         {fastrak::station_command('l', st, std::vector<double>{1}), fastrak::station_command('R', st),
          fastrak::station_command('b', st), fastrak::station_command('H', st, h),
          fastrak::output_list_command(st, config_.output_list)}) {
      if ((o = send(command)) != Outcome::ok) return o;
    }
  }
  if (config_.tip_offset) {
    const double n[3] = {config_.tip_offset->x(), config_.tip_offset->y(), config_.tip_offset->z()};
    if ((o = send(fastrak::station_command('N', config_.stylus_station, n))) != Outcome::ok) return o;
  }
  if ((o = send(config_.units == LengthUnit::cm ? "u" : "U")) != Outcome::ok) return o;
  if ((o = send(config_.format == fastrak::Format::binary ? "f" : "F")) != Outcome::ok) return o;
  if ((o = send("S")) != Outcome::ok) return o;
  if ((o = await_status(status)) != Outcome::ok) return o;
  const bool want_binary = config_.format == fastrak::Format::binary;
  const bool want_cm = config_.units == LengthUnit::cm;
  if (status.binary() != want_binary || status.centimetres() != want_cm) {
    message = "the device did not take the output format or units (status flags " + std::to_string(status.flags) + ")";
    return Outcome::disconnected;
  }
  {
    std::lock_guard lock(parser_mutex_);
    parser_.reset();
    parser_.set_format(config_.format);
    parser_.clear_output_lists();
    for (int st : config_.stations) parser_.set_output_list(st, config_.output_list);
  }
  if (config_.continuous) return send("C");
  return Outcome::ok;
}

FastrakSource::Outcome FastrakSource::stream(SerialPort& port, std::stop_token stop, std::string& message) {
  const auto poll_period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / config_.poll_rate_hz));
  auto last_record = Clock::now();
  auto next_poll = Clock::now();
  std::string chunk;
  std::vector<fastrak::Record> records;
  int error = 0;
  while (!stop.stop_requested()) {
    auto now = Clock::now();
    auto timeout = kReadSlice;
    if (!config_.continuous) {
      if (now >= next_poll) {
        if (port.write_all("P" + config_.line_ending, kWriteTimeout, &error) == SerialPort::Result::closed) {
          message = "write failed: " + reason(error);
          return Outcome::disconnected;
        }
        next_poll += poll_period;
        if (next_poll < now) next_poll = now + poll_period;
      }
      timeout = std::clamp(std::chrono::duration_cast<milliseconds>(next_poll - now), milliseconds{1}, kReadSlice);
    }
    chunk.clear();
    const auto r = port.read_some(chunk, timeout, &error);
    if (r == SerialPort::Result::closed) {
      message = "read failed: " + reason(error);
      return Outcome::disconnected;
    }
    now = Clock::now();
    if (r == SerialPort::Result::ok) {
      {
        std::lock_guard lock(parser_mutex_);
        parser_.feed(chunk, records);
      }
      if (!records.empty()) last_record = now;
      publish_records(records, now);
      sync_parser_counters();
    }
    if (now - last_record > config_.silence_timeout) {
      set_status(SourceStatus::stalled,
                 "no record for " + std::to_string(config_.silence_timeout.count()) + " ms; re-initializing");
      const Outcome o = initialize(port, stop, message);
      if (o != Outcome::ok) return o;
      set_status(SourceStatus::running);
      last_record = Clock::now();
      next_poll = last_record;
    }
  }
  // Leave the device quiet for whoever opens it next.
  port.write_all("c" + config_.line_ending, milliseconds{100});
  return Outcome::stopped;
}

void FastrakSource::run(std::stop_token stop) {
  auto backoff = config_.reconnect_initial;
  bool lost_connection = false;
  while (!stop.stop_requested()) {
    set_status(SourceStatus::connecting, "opening " + config_.port.string());
    SerialPort port;
    try {
      port = SerialPort(config_.port, config_.baud);
    } catch (const IoError& e) {
      set_status(SourceStatus::disconnected, e.what());
      if (!sleep_for(stop, backoff)) break;
      backoff = std::min(backoff * 2, config_.reconnect_max);
      continue;
    }
    std::string message;
    Outcome o = initialize(port, stop, message);
    if (o == Outcome::stopped) break;
    if (o != Outcome::ok) {
      port.close();
      set_status(SourceStatus::disconnected, message);
      if (!sleep_for(stop, backoff)) break;
      backoff = std::min(backoff * 2, config_.reconnect_max);
      continue;
    }
    if (lost_connection) counters_.reconnects.fetch_add(1);
    backoff = config_.reconnect_initial;
    set_status(SourceStatus::running);
    o = stream(port, stop, message);
    if (o == Outcome::stopped) break;
    counters_.disconnects.fetch_add(1);
    lost_connection = true;
    port.close();
    {
      std::lock_guard lock(parser_mutex_);
      parser_.reset();
    }
    set_status(SourceStatus::disconnected, message);
    if (!sleep_for(stop, backoff)) break;
  }
}

}  // namespace scanpaint::tracking
