#include "tracking/virtual_fastrak.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <deque>
#include <numbers>
#include <system_error>

#include "core/errors.h"
#include "core/units.h"

namespace scanpaint::tracking {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kCmPerInch = 2.54;
// If nobody reads the line for this long, the device's output is lost rather than queued forever.
constexpr std::size_t kMaxPendingBytes = 16 * 1024;

double parse_number(std::string_view text, std::string_view entry) {
  double v = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw InvalidInput("faults: '" + std::string(entry) + "': '" + std::string(text) + "' is not a number");
  }
  return v;
}

std::int64_t to_ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

}  // namespace

FaultPlan parse_fault_plan(std::string_view text) {
  FaultPlan plan;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view entry = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    start = comma == std::string_view::npos ? text.size() + 1 : comma + 1;
    if (entry.empty()) continue;
    const std::size_t eq = entry.find('=');
    if (eq == std::string_view::npos) throw InvalidInput("faults: '" + std::string(entry) + "' is not key=value");
    const std::string_view key = entry.substr(0, eq);
    const std::string_view value = entry.substr(eq + 1);
    auto probability = [&]() {
      const double p = parse_number(value, entry);
      if (p < 0 || p > 1) throw InvalidInput("faults: '" + std::string(entry) + "': a probability must be in [0, 1]");
      return p;
    };
    if (key == "garbage") {
      plan.garbage_probability = probability();
    } else if (key == "drop") {
      plan.drop_probability = probability();
    } else if (key == "truncate") {
      plan.truncate_probability = probability();
    } else if (key == "error") {
      plan.error_probability = probability();
    } else if (key == "disconnect") {
      const std::size_t colon = value.find(':');
      plan.disconnect_at_s = parse_number(value.substr(0, colon), entry);
      if (colon != std::string_view::npos) plan.disconnect_for_s = parse_number(value.substr(colon + 1), entry);
      if (*plan.disconnect_at_s < 0 || !(plan.disconnect_for_s > 0)) {
        throw InvalidInput("faults: '" + std::string(entry) + "': disconnect=T[:D] needs T >= 0 and D > 0");
      }
    } else if (key == "reset") {
      plan.reset_at_s = parse_number(value, entry);
      if (*plan.reset_at_s < 0) throw InvalidInput("faults: '" + std::string(entry) + "': reset=T needs T >= 0");
    } else {
      throw InvalidInput("faults: unknown fault '" + std::string(key) +
                         "' (garbage, drop, truncate, error, disconnect, reset)");
    }
  }
  return plan;
}

struct VirtualFastrak::DeviceState {
  bool continuous = false;
  fastrak::Format format = fastrak::Format::ascii;
  bool centimetres = false;
  std::vector<int> lists[fastrak::kMaxStations];
  bool active[fastrak::kMaxStations] = {};
  bool has_sensor[fastrak::kMaxStations] = {};
  Eigen::Vector3d tip_offset_in[fastrak::kMaxStations];
  Eigen::Vector3d hemisphere[fastrak::kMaxStations];
  Clock::time_point next_cycle{};
  Clock::time_point silent_until{};
  Clock::time_point line_free_at{};
  fastrak::CommandScanner scanner;
  std::string out;
  std::uint64_t queued_total = 0;
  std::uint64_t written_total = 0;
  std::deque<std::pair<std::uint64_t, Emission>> marks;  // end offset of each record in the output stream
  bool disconnected = false;
  bool disconnect_done = false;
  bool reset_done = false;
  Clock::time_point reconnect_at{};
};

VirtualFastrak::VirtualFastrak(std::shared_ptr<const VirtualWorld> world, VirtualFastrakConfig config)
    : world_(std::move(world)), config_(std::move(config)), state_(std::make_unique<DeviceState>()), rng_(config_.seed) {
  if (!world_) throw InvalidInput("virtual fastrak: no world");
  if (!(config_.rate_hz > 0 && config_.rate_hz <= 10000)) throw InvalidInput("virtual fastrak: rate must be in (0, 10000] Hz");
  if (!(config_.noise_in >= 0) || !(config_.noise_deg >= 0) || !std::isfinite(config_.noise_in) || !std::isfinite(config_.noise_deg)) {
    throw InvalidInput("virtual fastrak: noise must be finite and >= 0");
  }
  if (config_.baud < 0) throw InvalidInput("virtual fastrak: baud must be >= 0");
  for (double p : {config_.faults.garbage_probability, config_.faults.drop_probability,
                   config_.faults.truncate_probability, config_.faults.error_probability}) {
    if (!(p >= 0 && p <= 1)) throw InvalidInput("virtual fastrak: fault probabilities must be in [0, 1]");
  }
  if (!config_.stylus_tip_offset_in.allFinite()) throw InvalidInput("virtual fastrak: tip offset is not finite");
  if (config_.distortion && !(config_.distortion->radius_in > 0)) {
    throw InvalidInput("virtual fastrak: distortion radius must be > 0");
  }
  if (config_.link.empty()) throw InvalidInput("virtual fastrak: no link path");
  power_up();
}

VirtualFastrak::~VirtualFastrak() { stop(); }

void VirtualFastrak::set_emission_callback(std::function<void(const Emission&)> callback) {
  if (thread_.joinable()) throw InvalidInput("virtual fastrak: set the emission callback before start()");
  callback_ = std::move(callback);
}

void VirtualFastrak::power_up() {
  DeviceState& s = *state_;
  s.continuous = false;
  s.format = fastrak::Format::ascii;
  s.centimetres = false;
  for (int i = 0; i < fastrak::kMaxStations; ++i) {
    s.lists[i] = fastrak::default_output_list();
    s.has_sensor[i] = i == 0 || (i == 1 && config_.reference_sensor);
    s.active[i] = s.has_sensor[i];
    s.tip_offset_in[i] = Eigen::Vector3d::Zero();
    s.hemisphere[i] = Eigen::Vector3d::UnitX();
  }
  s.tip_offset_in[0] = config_.factory_tip_offset_in.value_or(config_.stylus_tip_offset_in);
  s.scanner = {};
  s.silent_until = {};
}

void VirtualFastrak::open_terminal() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0) throw IoError(config_.link, std::string("posix_openpt failed: ") + std::strerror(errno));
  char name[128];
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0 || ::ptsname_r(master, name, sizeof name) != 0) {
    const int error = errno;
    ::close(master);
    throw IoError(config_.link, std::string("cannot prepare the pseudo-terminal: ") + std::strerror(error));
  }
  ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  ::fcntl(master, F_SETFD, FD_CLOEXEC);
  // Holding the slave open keeps the terminal alive between the driver's connections, and making it raw
  // here keeps the line discipline from echoing records back as commands before the driver configures it.
  const int slave = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave < 0) {
    const int error = errno;
    ::close(master);
    throw IoError(name, std::string("cannot open the pseudo-terminal slave: ") + std::strerror(error));
  }
  termios tio{};
  ::tcgetattr(slave, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(slave, TCSANOW, &tio);

  std::error_code ec;
  const auto link_status = std::filesystem::symlink_status(config_.link, ec);
  if (!ec && std::filesystem::exists(link_status) && !std::filesystem::is_symlink(link_status)) {
    ::close(master);
    ::close(slave);
    throw IoError(config_.link, "exists and is not a symbolic link; refusing to replace it");
  }
  const std::filesystem::path temp = config_.link.string() + ".tmp-" + std::to_string(::getpid());
  std::filesystem::remove(temp, ec);
  std::filesystem::create_symlink(name, temp, ec);
  if (!ec) std::filesystem::rename(temp, config_.link, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    ::close(master);
    ::close(slave);
    throw IoError(config_.link, "cannot link the pseudo-terminal here: " + ec.message());
  }
  master_fd_ = master;
  slave_fd_ = slave;
  std::lock_guard lock(mutex_);
  slave_path_ = name;
}

void VirtualFastrak::close_terminal() noexcept {
  std::filesystem::path slave;
  {
    std::lock_guard lock(mutex_);
    slave = slave_path_;
  }
  std::error_code ec;
  if (!slave.empty() && std::filesystem::is_symlink(std::filesystem::symlink_status(config_.link, ec)) &&
      std::filesystem::read_symlink(config_.link, ec) == slave) {
    std::filesystem::remove(config_.link, ec);
  }
  if (master_fd_ >= 0) ::close(master_fd_);
  if (slave_fd_ >= 0) ::close(slave_fd_);
  master_fd_ = slave_fd_ = -1;
  state_->out.clear();
  state_->marks.clear();
  state_->queued_total = state_->written_total = 0;
}

void VirtualFastrak::start() {
  if (thread_.joinable()) throw InvalidInput("virtual fastrak: already started");
  open_terminal();
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

void VirtualFastrak::stop() noexcept {
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
  close_terminal();
}

std::filesystem::path VirtualFastrak::slave_path() const {
  std::lock_guard lock(mutex_);
  return slave_path_;
}

VirtualFastrakStats VirtualFastrak::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

double VirtualFastrak::script_time_s() const {
  const std::int64_t start = script_start_ns_.load();
  if (start < 0) return -1.0;
  return static_cast<double>(to_ns(Clock::now()) - start) * 1e-9;
}

void VirtualFastrak::run(std::stop_token stop) {
  DeviceState& s = *state_;
  std::vector<fastrak::Command> commands;
  char buffer[1024];
  while (!stop.stop_requested()) {
    Clock::time_point now = Clock::now();
    if (s.disconnected) {
      if (now >= s.reconnect_at) {
        try {
          open_terminal();
          power_up();
          s.disconnected = false;
        } catch (const std::exception&) {
          s.reconnect_at = now + std::chrono::milliseconds(100);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    if (config_.faults.disconnect_at_s && !s.disconnect_done && script_time_s() >= *config_.faults.disconnect_at_s) {
      close_terminal();
      s.disconnected = true;
      s.disconnect_done = true;
      s.reconnect_at = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.faults.disconnect_for_s));
      std::lock_guard lock(mutex_);
      ++stats_.disconnects;
      continue;
    }
    if (config_.faults.reset_at_s && !s.reset_done && script_time_s() >= *config_.faults.reset_at_s) {
      s.reset_done = true;
      power_up();
    }

    auto wait = std::chrono::nanoseconds(std::chrono::milliseconds(20));
    if (s.continuous) wait = std::clamp<std::chrono::nanoseconds>(s.next_cycle - now, std::chrono::nanoseconds(0), wait);
    const timespec timeout{0, static_cast<long>(wait.count())};
    pollfd pfd{master_fd_, static_cast<short>(POLLIN | (s.out.empty() ? 0 : POLLOUT)), 0};
    const int ready = ::ppoll(&pfd, 1, &timeout, nullptr);
    now = Clock::now();
    if (ready > 0 && (pfd.revents & POLLIN)) {
      while (true) {
        const ssize_t n = ::read(master_fd_, buffer, sizeof buffer);
        if (n <= 0) break;
        if (now < s.silent_until) continue;  // reinitializing: deaf
        commands.clear();
        s.scanner.feed(std::string_view(buffer, static_cast<std::size_t>(n)), commands);
        for (const auto& c : commands) {
          // Ctrl-Y deafens the device to whatever follows it, even in the same read.
          if (now < s.silent_until) break;
          handle(c, now);
        }
      }
    } else if (ready > 0 && (pfd.revents & POLLHUP)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (s.continuous && now >= s.next_cycle && now >= s.silent_until) {
      emit_cycle(now, false);
      int active = 0;
      for (bool a : s.active) active += a ? 1 : 0;
      const auto period = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(std::max(active, 1) / config_.rate_hz));
      s.next_cycle += period;
      if (s.next_cycle <= now) s.next_cycle = now + period;
    }
    flush_output();
  }
}

void VirtualFastrak::handle(const fastrak::Command& command, Clock::time_point now) {
  DeviceState& s = *state_;
  bool accepted = true;
  auto start_script_clock = [&] {
    std::int64_t expected = -1;
    script_start_ns_.compare_exchange_strong(expected, to_ns(now));
  };
  const auto params = fastrak::parse_parameters(command.parameters);
  auto station_index = [&]() -> int {
    if (!params || params->empty()) return -1;
    const double st = (*params)[0];
    if (st != std::floor(st) || st < 1 || st > fastrak::kMaxStations) return -1;
    return static_cast<int>(st) - 1;
  };
  switch (command.letter) {
    case 'P':
      start_script_clock();
      emit_cycle(now, true);
      break;
    case 'C':
      start_script_clock();
      if (!s.continuous) s.next_cycle = now;
      s.continuous = true;
      break;
    case 'c':
      s.continuous = false;
      break;
    case 'U':
      s.centimetres = false;
      break;
    case 'u':
      s.centimetres = true;
      break;
    case 'F':
      s.format = fastrak::Format::ascii;
      break;
    case 'f':
      s.format = fastrak::Format::binary;
      break;
    case 'S': {
      fastrak::StatusRecord status;
      status.station = 1;
      for (int i = 0; i < fastrak::kMaxStations; ++i) {
        if (s.active[i]) {
          status.station = i + 1;
          break;
        }
      }
      status.flags = (s.format == fastrak::Format::binary ? 1u : 0u) | (s.centimetres ? 2u : 0u) |
                     (s.continuous ? 8u : 0u);
      status.version = "3.0";
      status.identification = "scanpaint virtual FASTRAK";
      const std::string text = fastrak::encode_status_record(status);
      s.out += text;
      s.queued_total += text.size();
      break;
    }
    case 'W':
      power_up();
      break;
    case fastrak::kReinitialize:
      power_up();
      s.silent_until = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.reinitialize_s));
      break;
    case 'l': {
      const int i = station_index();
      if (i < 0 || params->size() != 2) {
        accepted = false;
        break;
      }
      const bool on = (*params)[1] != 0;
      if (on && !s.has_sensor[i]) {
        accepted = false;  // no sensor plugged in at that station
        break;
      }
      s.active[i] = on;
      break;
    }
    case 'O': {
      const int i = station_index();
      if (i < 0 || params->size() < 2) {
        accepted = false;
        break;
      }
      std::vector<int> items;
      for (std::size_t k = 1; k < params->size(); ++k) items.push_back(static_cast<int>((*params)[k]));
      try {
        fastrak::validate_output_list(items);
        s.lists[i] = std::move(items);
      } catch (const InvalidInput&) {
        accepted = false;
      }
      break;
    }
    case 'H':
    case 'N': {
      const int i = station_index();
      if (i < 0 || params->size() != 4) {
        accepted = false;
        break;
      }
      const Eigen::Vector3d v((*params)[1], (*params)[2], (*params)[3]);
      if (command.letter == 'H') {
        s.hemisphere[i] = v;
      } else {
        s.tip_offset_in[i] = s.centimetres ? Eigen::Vector3d(v / kCmPerInch) : v;
      }
      break;
    }
    case 'e':
    case 'R':
    case 'A':
    case 'B':
    case 'b':
    case 'x':
    case 'v':
      accepted = params.has_value();
      break;
    default:
      accepted = false;
      break;
  }
  std::lock_guard lock(mutex_);
  ++stats_.commands;
  if (!accepted) ++stats_.rejected_commands;
}

void VirtualFastrak::emit_cycle(Clock::time_point now, bool polled) {
  DeviceState& s = *state_;
  if (master_fd_ < 0) return;
  const double t = script_time_s();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  int active = 0;
  std::size_t cycle_bytes = 0;
  for (int i = 0; i < fastrak::kMaxStations; ++i) {
    if (!s.active[i]) continue;
    ++active;
    cycle_bytes += fastrak::record_bytes(s.lists[i], s.format);
  }
  if (active == 0) return;
  {
    std::lock_guard lock(mutex_);
    ++stats_.cycles;
  }
  if (!polled && config_.baud > 0) {
    if (now < s.line_free_at) {
      std::lock_guard lock(mutex_);
      stats_.records_dropped += static_cast<std::uint64_t>(active);
      return;
    }
    s.line_free_at = now + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(static_cast<double>(cycle_bytes) * 10.0 / config_.baud));
  }
  if (s.out.size() > kMaxPendingBytes) {
    std::lock_guard lock(mutex_);
    stats_.records_dropped += static_cast<std::uint64_t>(active);
    return;
  }
  if (u(rng_) < config_.faults.garbage_probability) {
    const int n = 1 + static_cast<int>(u(rng_) * 24);
    for (int k = 0; k < n; ++k) s.out += static_cast<char>(static_cast<int>(u(rng_) * 256));
    s.queued_total += static_cast<std::uint64_t>(n);
  }
  const HandState hand = world_->hand(t);
  const RigidPose object_sensor = world_->object_sensor(t);
  std::string record_bytes;
  for (int i = 0; i < fastrak::kMaxStations; ++i) {
    if (!s.active[i]) continue;
    Emission e;
    e.script_t_s = t;
    e.station = i + 1;
    Eigen::Vector3d sensor;
    Eigen::Quaterniond rotation;
    if (i == 0) {
      rotation = hand.orientation;
      sensor = hand.tip - rotation * config_.stylus_tip_offset_in;
      e.pressed = hand.pressed;
    } else {
      rotation = object_sensor.orientation;
      sensor = object_sensor.position;
    }
    Eigen::Vector3d measured = sensor + config_.noise_in * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
    const Eigen::Vector3d spin = config_.noise_deg * kRadiansPerDegree * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
    Eigen::Quaterniond measured_rotation = rotation;
    if (spin.norm() > 0) measured_rotation = Eigen::Quaterniond(Eigen::AngleAxisd(spin.norm(), spin.normalized())) * rotation;
    if (config_.distortion) {
      const FieldDistortion& d = *config_.distortion;
      const Eigen::Vector3d away = sensor - d.centre_in;
      const double w = std::exp(-away.squaredNorm() / (2 * d.radius_in * d.radius_in));
      const Eigen::Vector3d dir = away.norm() > 1e-9 ? Eigen::Vector3d(away.normalized()) : Eigen::Vector3d::UnitX();
      measured += d.strength_in * w * dir;
      measured_rotation = Eigen::Quaterniond(Eigen::AngleAxisd(d.twist_deg * kRadiansPerDegree * w, Eigen::Vector3d::UnitZ())) * measured_rotation;
    }
    measured_rotation.normalize();
    e.true_position_in = sensor + rotation * s.tip_offset_in[i];
    e.true_orientation = rotation;
    e.reported_position_in = measured + measured_rotation * s.tip_offset_in[i];
    e.reported_orientation = measured_rotation;
    if (u(rng_) < config_.faults.error_probability) e.error_code = 'E';

    fastrak::Record r;
    r.station = i + 1;
    r.error_code = e.error_code;
    r.position = s.centimetres ? Eigen::Vector3d(e.reported_position_in * kCmPerInch) : e.reported_position_in;
    fastrak::set_record_orientation(r, measured_rotation);
    r.stylus_pressed = e.pressed;
    record_bytes.clear();
    try {
      fastrak::encode_record(r, s.lists[i], s.format, record_bytes);
    } catch (const InvalidInput&) {
      // Out of the device's range (an ASCII field overflows): the device has no solution to send.
      std::lock_guard lock(mutex_);
      ++stats_.records_dropped;
      continue;
    }
    if (u(rng_) < config_.faults.drop_probability) {
      std::lock_guard lock(mutex_);
      ++stats_.records_dropped;
      continue;
    }
    if (u(rng_) < config_.faults.truncate_probability) {
      record_bytes.resize(1 + static_cast<std::size_t>(u(rng_) * static_cast<double>(record_bytes.size() - 1)));
      e.truncated = true;
    }
    s.out += record_bytes;
    s.queued_total += record_bytes.size();
    s.marks.emplace_back(s.queued_total, e);
    std::lock_guard lock(mutex_);
    ++stats_.records_sent;
  }
  flush_output();
}

void VirtualFastrak::flush_output() {
  DeviceState& s = *state_;
  if (master_fd_ < 0) return;
  while (!s.out.empty()) {
    const ssize_t n = ::write(master_fd_, s.out.data(), s.out.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    s.out.erase(0, static_cast<std::size_t>(n));
    s.written_total += static_cast<std::uint64_t>(n);
  }
  if (s.marks.empty()) return;
  const Clock::time_point now = Clock::now();
  while (!s.marks.empty() && s.marks.front().first <= s.written_total) {
    Emission e = s.marks.front().second;
    s.marks.pop_front();
    e.written = now;
    if (!callback_) continue;
    try {
      callback_(e);
    } catch (...) {
      // An observer's failure must not stop the device.
    }
  }
}

}  // namespace scanpaint::tracking
