#include "app/tracker_session.h"

#include <algorithm>
#include <cstdlib>
#include <string>
#include <system_error>

#include "core/errors.h"
#include "tracking/fastrak_source.h"
#include "tracking/opentrack_source.h"
#include "tracking/replay_source.h"
#include "tracking/source_spec.h"

namespace scanpaint::app {

const char* to_string(TrackerKind kind) {
  switch (kind) {
    case TrackerKind::fastrak:
      return "Fastrak (serial)";
    case TrackerKind::virtual_fastrak:
      return "virtual Fastrak";
    case TrackerKind::opentrack:
      return "OpenTrack UDP";
    case TrackerKind::replay:
      return "POSES.csv replay";
    case TrackerKind::spec:
      return "source spec (OpenXR, VRPN, DTrack)";
  }
  return "?";
}

session::TrackerSettings to_project_settings(const TrackerSettings& s, const session::TrackerSettings& base) {
  session::TrackerSettings p = base;
  p.stylus_station = s.stylus_station;
  p.reference_station = s.reference_station;
  switch (s.kind) {
    case TrackerKind::fastrak:
      p.source = "fastrak";
      p.device = s.serial_port;
      break;
    case TrackerKind::virtual_fastrak:
      p.source = "virtual_fastrak";
      p.device.clear();
      break;
    case TrackerKind::opentrack:
      p.source = "opentrack";
      p.device = s.opentrack_address + ":" + std::to_string(s.opentrack_port);
      break;
    case TrackerKind::replay:
      p.source = "replay";
      p.device = s.replay_path;
      break;
    case TrackerKind::spec:
      p.source = "spec";
      p.device = s.source_spec;
      break;
  }
  p.baud = s.baud;
  p.replay_speed = s.replay_speed;
  p.replay_loop = s.replay_loop;
  p.virtual_fastrak.hand = s.script.kind == tracking::HandScript::Kind::idle ? "idle" : "scan";
  p.virtual_fastrak.scan_count = static_cast<std::uint32_t>(std::min<std::size_t>(s.script.scan_count, 10000000));
  p.virtual_fastrak.inches_per_mesh_unit = s.inches_per_mesh_unit;
  p.virtual_fastrak.rate_hz = s.rate_hz;
  p.virtual_fastrak.noise_in = s.noise_in;
  p.virtual_fastrak.seed = s.seed;
  return p;
}

TrackerSettings from_project_settings(const session::TrackerSettings& p) {
  TrackerSettings s;
  s.stylus_station = p.stylus_station;
  s.reference_station = p.reference_station;
  if (p.source == "none") return s;
  if (p.source == "fastrak") {
    s.kind = TrackerKind::fastrak;
    if (!p.device.empty()) s.serial_port = p.device;
  } else if (p.source == "virtual_fastrak") {
    s.kind = TrackerKind::virtual_fastrak;
  } else if (p.source == "opentrack") {
    s.kind = TrackerKind::opentrack;
    // "address:port"; a device without a port keeps the default port.
    const auto colon = p.device.rfind(':');
    if (colon == std::string::npos) {
      if (!p.device.empty()) s.opentrack_address = p.device;
    } else {
      s.opentrack_address = p.device.substr(0, colon);
      const int port = std::atoi(p.device.c_str() + colon + 1);
      if (port > 0 && port < 65536) s.opentrack_port = port;
    }
  } else if (p.source == "replay") {
    s.kind = TrackerKind::replay;
    s.replay_path = p.device;
  } else if (p.source == "spec") {
    s.kind = TrackerKind::spec;
    s.source_spec = p.device;
  }
  s.baud = p.baud;
  s.replay_speed = p.replay_speed;
  s.replay_loop = p.replay_loop;
  s.script.kind =
      p.virtual_fastrak.hand == "idle" ? tracking::HandScript::Kind::idle : tracking::HandScript::Kind::scan;
  s.script.scan_count = p.virtual_fastrak.scan_count;
  s.inches_per_mesh_unit = p.virtual_fastrak.inches_per_mesh_unit;
  s.rate_hz = p.virtual_fastrak.rate_hz;
  s.noise_in = p.virtual_fastrak.noise_in;
  s.seed = p.virtual_fastrak.seed;
  return s;
}

namespace {

std::filesystem::path make_device_dir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "scanpaint-fastrak-XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw IoError(pattern, "cannot create a directory for the virtual Fastrak");
  return pattern;
}

double inches_per_unit_for(const Mesh& mesh, double requested) {
  if (requested > 0) return requested;
  if (const auto m = metres_per_unit(mesh.units)) return *m / 0.0254;
  const double diagonal = bounds(mesh).diagonal();
  if (!(diagonal > 0)) throw InvalidInput("the mesh has no extent to play the virtual Fastrak's object");
  return 8.0 / diagonal;
}

}  // namespace

TrackerSession::TrackerSession() = default;
TrackerSession::~TrackerSession() { stop(); }

void TrackerSession::start(const TrackerSettings& settings, const Mesh* mesh) {
  stop();
  last_error_.clear();
  const int stylus = settings.stylus_station;
  const std::optional<int> reference = settings.reference_station;
  if (stylus < 1 || (reference && (*reference < 1 || *reference == stylus)))
    throw InvalidInput("tracker: the stylus station (" + std::to_string(stylus) +
                       ") and the reference station must be different positive stations");
  try {
    switch (settings.kind) {
      case TrackerKind::fastrak: {
        tracking::FastrakConfig config;
        config.port = settings.serial_port;
        config.baud = settings.baud;
        config.stylus_station = stylus;
        config.stations = {stylus};
        if (reference) config.stations.push_back(*reference);
        source_ = std::make_unique<tracking::FastrakSource>(config);  // checks the stations are 1..4
        break;
      }
      case TrackerKind::virtual_fastrak: {
        if (!mesh) throw InvalidInput("the virtual Fastrak needs a mesh to play the object: open one first");
        if (stylus != 1 || (reference && *reference != 2))
          throw InvalidInput("the virtual Fastrak has its stylus on station 1 and its object sensor on station 2");
        const double inches_per_unit = inches_per_unit_for(*mesh, settings.inches_per_mesh_unit);
        const Similarity placement = tracking::random_placement(*mesh, inches_per_unit, settings.seed);
        world_ = std::make_shared<const tracking::VirtualWorld>(*mesh, placement, settings.script, settings.world);
        device_dir_ = make_device_dir();
        tracking::VirtualFastrakConfig device_config;
        device_config.link = device_dir_ / "fastrak";
        device_config.rate_hz = settings.rate_hz;
        device_config.noise_in = settings.noise_in;
        device_config.seed = settings.seed;
        device_config.reference_sensor = settings.reference_sensor || reference.has_value();
        device_ = std::make_unique<tracking::VirtualFastrak>(world_, device_config);
        device_->start();
        tracking::FastrakConfig config;
        config.port = device_config.link;
        // The emulator needs no pause between initialization commands.
        config.command_pause = std::chrono::milliseconds(0);
        if (device_config.reference_sensor) config.stations = {1, 2};
        source_ = std::make_unique<tracking::FastrakSource>(config);
        virtual_inches_per_unit_ = inches_per_unit;
        break;
      }
      case TrackerKind::opentrack: {
        if (settings.opentrack_port < 0 || settings.opentrack_port > 65535)
          throw InvalidInput("OpenTrack port " + std::to_string(settings.opentrack_port) + " is not a UDP port");
        if (reference)
          throw InvalidInput("OpenTrack sends one pose (the stylus): choose no reference station");
        tracking::OpenTrackConfig config;
        config.station = stylus;
        config.address = settings.opentrack_address;
        config.port = static_cast<std::uint16_t>(settings.opentrack_port);
        source_ = std::make_unique<tracking::OpenTrackSource>(config);
        break;
      }
      case TrackerKind::replay: {
        if (settings.replay_path.empty()) throw InvalidInput("choose a POSES.csv to replay");
        tracking::ReplayConfig config;
        config.speed = settings.replay_speed;
        config.loop = settings.replay_loop;
        source_ = std::make_unique<tracking::ReplaySource>(std::filesystem::path(settings.replay_path), config);
        break;
      }
      case TrackerKind::spec: {
        // Every spec source delivers the stylus as station 1 and the object's sensor as station 2.
        if (stylus != 1 || (reference && *reference != 2))
          throw InvalidInput("a source named by spec has its stylus on station 1 and its object sensor on station 2");
        source_ = tracking::open_source(settings.source_spec);
        break;
      }
    }
    source_->start();
  } catch (...) {
    stop();
    throw;
  }
}

void TrackerSession::stop() noexcept {
  if (recorder_) {
    try {
      recorder_->commit();
    } catch (const std::exception& e) {
      last_error_ = e.what();
    }
    recorder_.reset();
  }
  if (source_) source_->stop();
  source_.reset();
  if (device_) device_->stop();
  device_.reset();
  world_.reset();
  virtual_inches_per_unit_.reset();
  if (!device_dir_.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(device_dir_, ignored);
    device_dir_.clear();
  }
  fresh_.clear();
  recent_.clear();
}

std::span<const tracking::PoseSample> TrackerSession::poll() {
  fresh_.clear();
  if (!source_) return {};
  source_->drain(fresh_);
  const auto now = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < fresh_.size(); ++i) recent_.push_back(now);
  while (!recent_.empty() && now - recent_.front() > std::chrono::seconds(1)) recent_.pop_front();
  if (!fresh_.empty()) latest_ = fresh_.back();
  if (recorder_) {
    try {
      for (const tracking::PoseSample& s : fresh_) recorder_->append(s);
    } catch (const std::exception& e) {
      // A failed disk write ends the recording; the partial file is discarded by the recorder.
      last_error_ = std::string("recording stopped: ") + e.what();
      recorder_.reset();
    }
  }
  return fresh_;
}

tracking::SourceStatus TrackerSession::status() const {
  return source_ ? source_->status() : tracking::SourceStatus::stopped;
}

std::string TrackerSession::status_line() const {
  if (!source_) return "no tracker";
  std::string line = source_->name() + ": " + std::string(tracking::to_string(source_->status()));
  const std::string message = source_->status_message();
  if (!message.empty()) line += " (" + message + ")";
  return line;
}

double TrackerSession::rate_hz() const { return static_cast<double>(recent_.size()); }

double TrackerSession::sample_age_ms() const { return source_ ? source_->age_summary().median_ms : 0.0; }

double TrackerSession::latency_ms() const {
  if (!source_) return 0;
  return std::chrono::duration<double, std::milli>(source_->estimated_device_latency()).count() + sample_age_ms();
}

LengthUnit TrackerSession::units() const { return source_ ? source_->units() : LengthUnit::in; }

void TrackerSession::start_recording(const std::filesystem::path& path) {
  if (!source_) throw InvalidInput("start a tracker before recording");
  recorder_ = std::make_unique<tracking::PoseLogRecorder>(path);
}

std::size_t TrackerSession::stop_recording() {
  if (!recorder_) return 0;
  const std::size_t n = recorder_->count();
  std::unique_ptr<tracking::PoseLogRecorder> recorder = std::move(recorder_);
  recorder->commit();
  return n;
}

std::size_t TrackerSession::recorded() const { return recorder_ ? recorder_->count() : 0; }

bool TrackerSession::virtual_script_finished() const { return device_ && device_->script_finished(); }

}  // namespace scanpaint::app
