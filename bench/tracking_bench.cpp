// Tracker input: samples per second the Fastrak driver parses (ASCII and binary records, through the same
// parser and conversion the driver thread runs), the cost of one DTrack datagram (decoded and turned into
// samples), and the age of a sample from the virtual device's write to the driver's queue, over a real
// pseudo-terminal at the device's own 120 Hz.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <random>
#include <cstdlib>
#include <unistd.h>

#include "io/mesh_io.h"
#include "tracking/dtrack_protocol.h"
#include "tracking/dtrack_emulator.h"
#include "tracking/dtrack_source.h"
#include "tracking/fastrak_source.h"
#ifdef SCANPAINT_HAVE_OPENXR
#include "tracking/openxr_motion.h"
#include "tracking/openxr_source.h"
#endif
#include "tracking/pose_prediction.h"
#include "tracking/sample_age.h"
#include "tracking/virtual_fastrak.h"
#include "tracking/vrpn_emulator.h"
#include "tracking/vrpn_source.h"

namespace scanpaint::tracking {
namespace {

using Clock = std::chrono::steady_clock;

std::string record_stream(fastrak::Format format, const std::vector<int>& list, std::size_t records) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> p(-30, 30);
  std::string out;
  for (std::size_t i = 0; i < records; ++i) {
    fastrak::Record r;
    r.station = 1 + static_cast<int>(i % 2);
    r.position = Eigen::Vector3d(p(rng), p(rng), p(rng));
    fastrak::set_record_orientation(r, Eigen::Quaterniond(p(rng), p(rng), p(rng), p(rng)).normalized());
    r.stylus_pressed = i % 3 == 0;
    fastrak::encode_record(r, list, format, out);
  }
  return out;
}

// range(0): 0 ASCII, 1 binary; range(1): 0 the driver's list (2,11,16,1), 1 the default list (2,4,1).
void BM_ParseRecords(benchmark::State& state) {
  const auto format = state.range(0) == 0 ? fastrak::Format::ascii : fastrak::Format::binary;
  const std::vector<int> list = state.range(1) == 0 ? fastrak::driver_output_list() : fastrak::default_output_list();
  constexpr std::size_t kRecords = 4096;
  const std::string stream = record_stream(format, list, kRecords);
  constexpr std::size_t kChunk = 512;  // a generous read from a serial port
  fastrak::RecordParser parser(format);
  parser.set_output_list(1, list);
  parser.set_output_list(2, list);
  std::vector<fastrak::Record> records;
  records.reserve(64);
  std::size_t samples = 0;
  for (auto _ : state) {
    for (std::size_t pos = 0; pos < stream.size(); pos += kChunk) {
      parser.feed(std::string_view(stream).substr(pos, kChunk), records);
      for (const auto& r : records) {
        auto s = sample_from_record(r, 1);
        benchmark::DoNotOptimize(s);
        ++samples;
      }
      records.clear();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.counters["record_bytes"] = static_cast<double>(fastrak::record_bytes(list, format));
}
BENCHMARK(BM_ParseRecords)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMicrosecond);

// One DTrack datagram decoded and turned into samples, as the receiver's thread does per frame. range(0): 0 a
// frame as DTrack sends it for a stylus body and an object body (fr, ts, 6dcal, 6d with three bodies, a
// 3d line), 1 the same with a 6df2 line of two Flysticks (the stylus a Flystick).
void BM_DTrackDecode(benchmark::State& state) {
  const bool flystick = state.range(0) == 1;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> p(-2000, 2000), u(-1, 1);
  dtrack::Frame frame;
  frame.frame = 123456;
  frame.time_of_day_s = 43210.123456;
  frame.calibrated_bodies = 3;
  for (int id = 0; id < 3; ++id) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    frame.bodies.push_back({id, 0.95, Eigen::Vector3d(p(rng), p(rng), p(rng)), q.toRotationMatrix()});
  }
  if (flystick) {
    frame.flystick_format = dtrack::FlystickFormat::new_6df2;
    for (int id = 0; id < 2; ++id) {
      dtrack::Flystick f;
      f.id = id;
      f.quality = 1;
      f.position_mm = Eigen::Vector3d(p(rng), p(rng), p(rng));
      f.rotation = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
      f.button_count = 6;
      f.buttons = 33;
      f.controllers = {-0.5, 0.75};
      frame.flysticks.push_back(f);
    }
  }
  const std::string datagram = dtrack::encode_frame(frame) + "3d 2 [7 1.000][1.000 2.000 3.000] [9 1.000][4.000 5.000 6.000]\r\n";
  DTrackConfig config;
  config.stylus_kind = flystick ? DTrackStylusKind::flystick : DTrackStylusKind::body;
  config.stylus_id = flystick ? 1 : 2;
  config.object_body_id = 0;
  if (flystick) config.force_controller = 1;
  for (auto _ : state) {
    dtrack::DecodeResult r = dtrack::decode_frame(datagram);
    if (!r.ok()) {
      state.SkipWithError(r.error.message.c_str());
      break;
    }
    auto samples = samples_from_dtrack_frame(*r.frame, config);
    benchmark::DoNotOptimize(samples);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * datagram.size()));
  state.counters["datagram_bytes"] = static_cast<double>(datagram.size());
}
BENCHMARK(BM_DTrackDecode)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The counters every sample-age benchmark reports: ages to the source's queue and to the consumer, in ms.
void report_sample_ages(benchmark::State& state, std::vector<double> to_queue_ms, std::vector<double> to_consumer_ms) {
  const SampleAgeSummary q = summarize_ages_ms(std::move(to_queue_ms));
  const SampleAgeSummary c = summarize_ages_ms(std::move(to_consumer_ms));
  state.counters["samples"] = static_cast<double>(q.count);
  state.counters["queue_p50_ms"] = q.median_ms;
  state.counters["queue_p99_ms"] = q.p99_ms;
  state.counters["queue_max_ms"] = q.max_ms;
  state.counters["consumer_p50_ms"] = c.median_ms;
  state.counters["consumer_p99_ms"] = c.p99_ms;
}

// range(0): 0 ASCII, 1 binary; range(1): samples to collect at 120 Hz.
void BM_SampleAgeDeviceToQueue(benchmark::State& state) {
  const auto format = state.range(0) == 0 ? fastrak::Format::ascii : fastrak::Format::binary;
  const auto wanted = static_cast<std::size_t>(state.range(1));
  Mesh mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  const double inches_per_unit = 8.0 / bounds(mesh).diagonal();
  const Similarity placement = random_placement(mesh, inches_per_unit, 7);
  HandScript idle;
  auto world = std::make_shared<const VirtualWorld>(std::move(mesh), placement, idle);
  const auto link = std::filesystem::temp_directory_path() / ("scanpaint-bench-fastrak-" + std::to_string(::getpid()));

  std::vector<double> to_queue_ms, to_consumer_ms;
  for (auto _ : state) {
    VirtualFastrakConfig device_config;
    device_config.link = link;
    VirtualFastrak device(world, device_config);
    std::mutex m;
    std::vector<Emission> emissions;
    device.set_emission_callback([&](const Emission& e) {
      std::lock_guard lock(m);
      emissions.push_back(e);
    });
    device.start();
    FastrakConfig config;
    config.port = link;
    config.format = format;
    config.command_pause = std::chrono::milliseconds(0);
    FastrakSource driver(config);
    driver.start();
    std::vector<PoseSample> samples;
    std::vector<Clock::time_point> popped;
    const auto give_up = Clock::now() + std::chrono::seconds(120);
    while (samples.size() < wanted && Clock::now() < give_up) {
      if (auto s = driver.pop_for(std::chrono::milliseconds(100))) {
        popped.push_back(Clock::now());
        samples.push_back(*s);
      }
    }
    driver.stop();
    device.stop();
    std::lock_guard lock(m);
    if (samples.size() != wanted || emissions.size() < samples.size()) {
      state.SkipWithError("the driver did not deliver every record");
      return;
    }
    for (std::size_t i = 0; i < samples.size(); ++i) {
      // Matched in order (no faults, no drops); the position check guards the pairing.
      if ((samples[i].position - emissions[i].reported_position_in).cwiseAbs().maxCoeff() > 0.01) {
        state.SkipWithError("samples and records do not pair up");
        return;
      }
      to_queue_ms.push_back(std::chrono::duration<double, std::milli>(samples[i].received - emissions[i].written).count());
      to_consumer_ms.push_back(std::chrono::duration<double, std::milli>(popped[i] - emissions[i].written).count());
    }
  }
  report_sample_ages(state, to_queue_ms, to_consumer_ms);
}
BENCHMARK(BM_SampleAgeDeviceToQueue)
    ->Args({0, 1200})
    ->Args({1, 1200})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// VRPN: the decoder's cost per Pos_Quat message, the stream fed in 1460-byte reads (one TCP segment) after the
// cookie and descriptions; range(0): 0 reports only, 1 with a Velocity after each (vrpn_Tracker_NULL's mix).
void BM_VrpnDecode(benchmark::State& state) {
  const vrpn::TimeValue t{1700000000, 0};
  std::string greeting = vrpn::encode_cookie();
  vrpn::encode_description(greeting, vrpn::system_type::sender_description, 0, "Tracker0", t);
  vrpn::encode_description(greeting, vrpn::system_type::type_description, 0, vrpn::type_name::pos_quat, t);
  vrpn::encode_description(greeting, vrpn::system_type::type_description, 1, vrpn::type_name::velocity, t);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> p(-1, 1);
  constexpr std::size_t kReports = 4096;
  std::string stream;
  for (std::size_t i = 0; i < kReports; ++i) {
    vrpn::PosQuat r;
    r.sensor = static_cast<std::int32_t>(i % 2);
    r.position = Eigen::Vector3d(p(rng), p(rng), p(rng));
    r.orientation = Eigen::Quaterniond(p(rng), p(rng), p(rng), p(rng)).normalized();
    vrpn::encode_message(stream, {t.seconds, static_cast<std::int32_t>(i % 1000000)}, 0, 0, vrpn::pos_quat_payload(r));
    if (state.range(0) == 1) vrpn::encode_message(stream, t, 0, 1, std::string(72, '\0'));
  }
  vrpn::StreamDecoder decoder;
  std::vector<vrpn::Event> events;
  decoder.feed(greeting, events);
  constexpr std::size_t kChunk = 1460;
  std::size_t reports = 0;
  for (auto _ : state) {
    for (std::size_t pos = 0; pos < stream.size(); pos += kChunk) {
      events.clear();
      decoder.feed(std::string_view(stream).substr(pos, kChunk), events);
      for (const auto& e : events) reports += e.kind == vrpn::Event::Kind::pos_quat ? 1 : 0;
      benchmark::DoNotOptimize(events.data());
    }
  }
  if (decoder.counters().malformed + decoder.counters().bytes_discarded != 0) state.SkipWithError("the stream did not decode");
  state.SetItemsProcessed(static_cast<std::int64_t>(reports));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
}
BENCHMARK(BM_VrpnDecode)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// VRPN: a sample's age from the emulator queuing its report (vrpn_emulator.h) to the client's queue and to
// the consumer, over TCP on loopback at 240 report cycles a second (stylus and object sensors).
void BM_VrpnSampleAge(benchmark::State& state) {
  const auto wanted = static_cast<std::size_t>(state.range(0));
  Mesh mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  const double inches_per_unit = 8.0 / bounds(mesh).diagonal();
  const Similarity placement = random_placement(mesh, inches_per_unit, 7);
  auto world = std::make_shared<const VirtualWorld>(std::move(mesh), placement, HandScript{});
  std::vector<double> to_queue_ms, to_consumer_ms;
  for (auto _ : state) {
    VrpnEmulatorConfig server_config;
    server_config.port = 0;
    server_config.rate_hz = 240;
    VrpnEmulator server(world, server_config);
    std::mutex m;
    std::map<std::pair<int, std::int64_t>, Clock::time_point> queued;
    server.set_emission_callback([&](const VrpnEmission& e) {
      std::lock_guard lock(m);
      queued[{e.sensor, e.time.total_microseconds()}] = e.queued;
    });
    server.start();
    VrpnConfig config;
    config.tracker = "Tracker0@tcp://127.0.0.1:" + std::to_string(server.port());
    config.object_sensor = 1;
    VrpnSource source(config);
    source.start();
    std::vector<PoseSample> samples;
    std::vector<Clock::time_point> popped;
    const auto give_up = Clock::now() + std::chrono::seconds(120);
    while (samples.size() < wanted && Clock::now() < give_up) {
      if (auto s = source.pop_for(std::chrono::milliseconds(100))) {
        popped.push_back(Clock::now());
        samples.push_back(*s);
      }
    }
    source.stop();
    server.stop();
    const auto anchor = source.clock_anchor();
    if (samples.size() != wanted || !anchor) {
      state.SkipWithError("the source did not deliver the samples");
      return;
    }
    std::lock_guard lock(m);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const std::int64_t us = anchor->first_server_us + std::llround((samples[i].t_s - anchor->first_t_s) * 1e6);
      const auto it = queued.find({samples[i].station == 1 ? 0 : 1, us});
      if (it == queued.end()) {
        state.SkipWithError("a sample matches no report");
        return;
      }
      to_queue_ms.push_back(std::chrono::duration<double, std::milli>(samples[i].received - it->second).count());
      to_consumer_ms.push_back(std::chrono::duration<double, std::milli>(popped[i] - it->second).count());
    }
  }
  report_sample_ages(state, to_queue_ms, to_consumer_ms);
}
BENCHMARK(BM_VrpnSampleAge)->Arg(2400)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// ART DTrack: a sample's age from the emulator sending its frame (dtrack_emulator.h) to the receiver's queue
// and to the consumer, UDP on loopback at 240 frames a second (a stylus body and an object body).
void BM_DTrackSampleAge(benchmark::State& state) {
  const auto wanted = static_cast<std::size_t>(state.range(0));
  Mesh mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  const double inches_per_unit = 8.0 / bounds(mesh).diagonal();
  const Similarity placement = random_placement(mesh, inches_per_unit, 7);
  auto world = std::make_shared<const VirtualWorld>(std::move(mesh), placement, HandScript{});
  std::vector<double> to_queue_ms, to_consumer_ms;
  for (auto _ : state) {
    DTrackConfig config;
    config.address = "127.0.0.1";
    config.port = 0;
    config.object_body_id = 1;
    DTrackSource source(config);
    DTrackEmulatorConfig sender_config;
    sender_config.port = source.port();
    sender_config.rate_hz = 240;
    sender_config.object_body_id = 1;
    DTrackEmulator sender(world, sender_config);
    std::mutex m;
    std::map<std::int64_t, Clock::time_point> sent;
    sender.set_emission_callback([&](const DTrackEmission& e) {
      std::lock_guard lock(m);
      sent[std::llround(e.time_of_day_s * 1e6)] = e.sent;
    });
    source.start();
    sender.start();
    std::vector<PoseSample> samples;
    std::vector<Clock::time_point> popped;
    const auto give_up = Clock::now() + std::chrono::seconds(120);
    while (samples.size() < wanted && Clock::now() < give_up) {
      if (auto s = source.pop_for(std::chrono::milliseconds(100))) {
        popped.push_back(Clock::now());
        samples.push_back(*s);
      }
    }
    sender.stop();
    source.stop();
    if (samples.size() != wanted) {
      state.SkipWithError("the receiver did not deliver the samples");
      return;
    }
    std::lock_guard lock(m);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      // t_s is DTrack's time of day, continued past midnight: the frame's own stamp (modulo a day).
      const std::int64_t us = std::llround(std::fmod(samples[i].t_s, 86400.0) * 1e6);
      const auto it = sent.find(us);
      if (it == sent.end()) continue;  // the stamp's rounding differs: that sample is left out
      to_queue_ms.push_back(std::chrono::duration<double, std::milli>(samples[i].received - it->second).count());
      to_consumer_ms.push_back(std::chrono::duration<double, std::milli>(popped[i] - it->second).count());
    }
  }
  report_sample_ages(state, to_queue_ms, to_consumer_ms);
}
BENCHMARK(BM_DTrackSampleAge)->Arg(2400)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

#if defined(SCANPAINT_HAVE_OPENXR) && defined(SCANPAINT_OPENXR_TEST_RUNTIME_PATH)
// OpenXR: a sample's age from the moment its pose is for to the source's queue and to the consumer, through
// Debian's Khronos loader and scanpaint's test runtime, polled at 240 Hz (the stylus and the object's VIVE
// tracker). The moment a pose is for is the XrTime the source asked xrLocateSpace for, mapped back to
// CLOCK_MONOTONIC by the runtime's own clock and taken from its locate log, not from the source (steady_clock
// is CLOCK_MONOTONIC in libstdc++). The age therefore counts the locate and input calls through the loader
// and the queue; a real runtime's own latency (its pose is a prediction for that time) comes before it.
void BM_OpenXrSampleAge(benchmark::State& state) {
  const auto wanted = static_cast<std::size_t>(state.range(0));
  Mesh mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  const double inches_per_unit = 8.0 / bounds(mesh).diagonal();
  const Similarity placement = random_placement(mesh, inches_per_unit, 7);
  const VirtualWorld world(std::move(mesh), placement, HandScript{});
  const auto dir = std::filesystem::temp_directory_path() / ("scanpaint-bench-openxr-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  OpenXrWorldOptions options;
  options.rate_hz = 240;
  options.object_role = "waist";
  write_openxr_motion(openxr_motion_from_world(world, options), dir / "motion.txt");
  write_openxr_runtime_manifest(dir / "runtime.json", SCANPAINT_OPENXR_TEST_RUNTIME_PATH, dir / "motion.txt");
  const auto log_path = dir / "locate.log";
  ::setenv("XR_RUNTIME_JSON", (dir / "runtime.json").c_str(), 1);
  ::setenv("SCANPAINT_OPENXR_LOCATE_LOG", log_path.c_str(), 1);
  std::vector<double> to_queue_ms, to_consumer_ms;
  std::string error;
  for (auto _ : state) {
    std::filesystem::remove(log_path);
    OpenXrConfig config;
    config.poll_rate_hz = 240;
    config.object_tracker_role = "waist";
    OpenXrSource source(config);
    source.start();
    std::vector<PoseSample> samples;
    std::vector<Clock::time_point> popped;
    const auto give_up = Clock::now() + std::chrono::seconds(120);
    while (samples.size() < wanted && Clock::now() < give_up) {
      if (auto s = source.pop_for(std::chrono::milliseconds(100))) {
        popped.push_back(Clock::now());
        samples.push_back(*s);
      }
    }
    source.stop();  // destroys the instance: the runtime writes its log
    const std::vector<OpenXrLocateRecord> log = read_openxr_locate_log(log_path);
    if (samples.size() != wanted) {
      error = "the source did not deliver the samples: " + source.status_message();
      break;
    }
    // Every locate was valid (no faults in the motion), so the samples and the log's records pair up in order;
    // the positions guard the pairing.
    if (log.size() < samples.size()) {
      error = "the runtime's log has fewer locates than samples";
      break;
    }
    for (std::size_t i = 0; i < samples.size() && error.empty(); ++i) {
      const OpenXrLocateRecord& r = log[i];
      const char* action = samples[i].station == 1 ? "stylus_pose" : "object_pose";
      if (r.action != action || (samples[i].position - r.position_m).norm() > 1e-5) {
        error = "samples and the runtime's locates do not pair up";
        break;
      }
      const Clock::time_point pose_time{std::chrono::nanoseconds(r.monotonic_ns)};
      to_queue_ms.push_back(std::chrono::duration<double, std::milli>(samples[i].received - pose_time).count());
      to_consumer_ms.push_back(std::chrono::duration<double, std::milli>(popped[i] - pose_time).count());
    }
    if (!error.empty()) break;
  }
  ::unsetenv("SCANPAINT_OPENXR_LOCATE_LOG");
  ::unsetenv("XR_RUNTIME_JSON");
  std::filesystem::remove_all(dir);
  if (!error.empty()) {
    state.SkipWithError(error.c_str());
    return;
  }
  report_sample_ages(state, to_queue_ms, to_consumer_ms);
}
BENCHMARK(BM_OpenXrSampleAge)->Arg(2400)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

// Not a timing: the brush cursor's error with and without latency prediction. The virtual world's hand traces
// loops around the bunny (cross-sections of its surface) at 0.5 m/s; samples at 120 Hz, with the Fastrak's
// noise (0.03 in RMS per axis) when range(1) is 1; each is shown range(0) ms after it was measured. The error
// is the distance from the cursor to the true tip at display time, over the pressed samples, in mm:
// raw (the newest sample), predicted by the last difference, by a 20 Hz low-passed velocity, and by that
// velocity damped where it changes (PredictionConfig::acceleration_damping = kCursorDamping, what the painter's
// cursor uses; SCANPAINT_BENCH_DAMPING=K tries another k).
constexpr double kCursorDamping = 1.0;
void BM_CursorPrediction(benchmark::State& state) {
  const double latency_s = static_cast<double>(state.range(0)) * 1e-3;
  const double noise_in = state.range(1) ? 0.03 : 0.0;
  Mesh mesh = io::read_mesh("/usr/share/glmark2/models/bunny.obj");
  const Aabb box = bounds(mesh);
  const double inches_per_unit = 8.0 / box.diagonal();
  const Similarity placement = random_placement(mesh, inches_per_unit, 7);
  HandScript script;
  script.kind = HandScript::Kind::strokes;
  script.stroke_speed_in_s = 0.5 / 0.0254;
  // Three loops: the vertices in thin slabs across the bunny's height, in order of angle about the slab's
  // centre, every few degrees.
  for (const float f : {0.3f, 0.5f, 0.7f}) {
    const float y = box.min.y() + f * (box.max.y() - box.min.y()), slab = 0.004f * box.diagonal();
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> ring;
    for (const Vec3f& p : mesh.positions)
      if (std::abs(p.y() - y) < slab) ring.push_back(p.cast<double>());
    for (const auto& p : ring) centre += p / static_cast<double>(ring.size());
    std::sort(ring.begin(), ring.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2(a.z() - centre.z(), a.x() - centre.x()) < std::atan2(b.z() - centre.z(), b.x() - centre.x());
    });
    std::vector<Eigen::Vector3d> stroke;
    for (std::size_t i = 0; i < ring.size(); i += std::max<std::size_t>(1, ring.size() / 90)) stroke.push_back(ring[i]);
    script.strokes.push_back(stroke);
  }
  const VirtualWorld world(std::move(mesh), placement, script);
  std::vector<double> raw_mm, last_mm, smooth_mm, damped_mm;
  const char* damping_env = std::getenv("SCANPAINT_BENCH_DAMPING");
  const double damping = damping_env ? std::atof(damping_env) : kCursorDamping;
  for (auto _ : state) {
    raw_mm.clear();
    last_mm.clear();
    smooth_mm.clear();
    damped_mm.clear();
    PosePrediction last({latency_s, 0.0, 0.1, 0.25});
    PosePrediction smooth({latency_s, 20.0, 0.1, 0.25});
    PosePrediction damped({latency_s, 20.0, 0.1, 0.25, damping});
    std::mt19937 rng(11);
    std::normal_distribution<double> noise(0.0, noise_in);
    for (double t = 0; t < world.script_duration_s(); t += 1.0 / 120) {
      const HandState hand = world.hand(t);
      PoseSample s;
      s.t_s = t;
      s.position = hand.tip;
      if (noise_in > 0) s.position += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      s.orientation = hand.orientation;
      s.pressed = hand.pressed;
      const PoseSample a = last.predict(s), b = smooth.predict(s), c = damped.predict(s);
      if (!hand.pressed) continue;
      const Eigen::Vector3d truth = world.hand(t + latency_s).tip;
      raw_mm.push_back((s.position - truth).norm() * 25.4);
      last_mm.push_back((a.position - truth).norm() * 25.4);
      smooth_mm.push_back((b.position - truth).norm() * 25.4);
      damped_mm.push_back((c.position - truth).norm() * 25.4);
    }
  }
  const auto summary = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  state.counters["samples"] = static_cast<double>(raw_mm.size());
  state.counters["raw_p50_mm"] = summary(raw_mm, 0.5);
  state.counters["raw_p95_mm"] = summary(raw_mm, 0.95);
  state.counters["last_p50_mm"] = summary(last_mm, 0.5);
  state.counters["last_p95_mm"] = summary(last_mm, 0.95);
  state.counters["lowpass_p50_mm"] = summary(smooth_mm, 0.5);
  state.counters["lowpass_p95_mm"] = summary(smooth_mm, 0.95);
  state.counters["damped_p50_mm"] = summary(damped_mm, 0.5);
  state.counters["damped_p95_mm"] = summary(damped_mm, 0.95);
}
BENCHMARK(BM_CursorPrediction)
    ->ArgNames({"latency_ms", "noise"})
    ->ArgsProduct({{10, 25, 50}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace scanpaint::tracking

BENCHMARK_MAIN();
