// `scanpaint emulate dtrack`: an ART DTrack controller sending the virtual world's measurements over UDP
// (tracking/dtrack_emulator.h), so that the DTrack path can be tried without the hardware.

#include <charconv>
#include <csignal>
#include <iostream>
#include <memory>
#include <thread>

#include "cli/commands.h"
#include "cli/emulate_script.h"
#include "cli/option_checks.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "registration/registration_file.h"
#include "tracking/dtrack_emulator.h"

namespace scanpaint::cli {
namespace emulate_dtrack_detail {

volatile std::sig_atomic_t g_dtrack_stop_requested = 0;
extern "C" void request_dtrack_stop(int) { g_dtrack_stop_requested = 1; }

// "host:port", "host" (port 5000) or ":port" (127.0.0.1).
std::pair<std::string, std::uint16_t> host_and_port(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  std::string host = colon == std::string::npos ? text : text.substr(0, colon);
  if (host.empty()) host = "127.0.0.1";
  std::uint16_t port = tracking::kDTrackDefaultPort;
  if (colon != std::string::npos) {
    const std::string p = text.substr(colon + 1);
    const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), port);
    if (p.empty() || ec != std::errc() || end != p.data() + p.size() || port == 0) {
      throw InvalidInput("--to: '" + text + "' is not HOST:PORT (a port from 1 to 65535)");
    }
  }
  return {host, port};
}

}  // namespace emulate_dtrack_detail

void add_emulate_dtrack_command(CLI::App& emulate) {
  struct Options {
    std::string object, to = "127.0.0.1:5000", truth, placement, strokes, faults, mesh_units;
    std::uint64_t seed = 1;
    double rate_hz = 60, noise_mm = 0.1, noise_deg = 0.05, lift_fraction = 0, dwell_s = 0.5, stroke_speed = 3.0;
    double pivot_s = 0, duration_s = 0;
    std::size_t scan = 0;
    std::vector<std::uint32_t> pairs;
    std::vector<double> tip_offset;
    int stylus_body = 0, flystick = -1, paint_button = 0, object_body = -1;
    bool old_flystick = false, ts2 = false, move_object = false, exit_when_done = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = emulate.add_subcommand(
      "dtrack",
      "A virtual ART DTrack controller: the object placed in a hidden room frame (millimetres) and a hand that moves "
      "the stylus (a 6d body or a Flystick), one UDP datagram per frame to --to. Runs until interrupted (or "
      "--duration).");
  cmd->add_option("--object", o->object, "The physical object's mesh")->required();
  cmd->add_option("--to", o->to, "Where to send the frames, HOST:PORT (DTrack's output setting)")->capture_default_str();
  cmd->add_option("--truth", o->truth, "Write the hidden placement here (REG.json: mesh_from_tracker, tracker in mm)");
  cmd->add_option("--seed", o->seed, "Seed of the random placement, the noise, the faults and the hand")->check(unsigned_64());
  cmd->add_option("--placement", o->placement, "Place the object by this REG.json instead of at random");
  cmd->add_option("--mesh-units", o->mesh_units, "Units of the mesh (m, cm, mm, in) when the file does not say");
  const CLI::Validator finite = finite_number<double>();
  cmd->add_option("--rate", o->rate_hz, "Frame rate (Hz), at most 1000")->capture_default_str()->check(positive_number());
  cmd->add_option("--noise-mm", o->noise_mm, "Position noise, RMS per axis (millimetres)")->capture_default_str()->check(non_negative_number());
  cmd->add_option("--noise-deg", o->noise_deg, "Orientation noise, RMS per axis (degrees)")->capture_default_str()->check(non_negative_number());
  auto* body = cmd->add_option("--stylus-body", o->stylus_body, "The stylus is this 6d body (id from 0)")->capture_default_str()
                   ->check(CLI::Range(0, 1000000));
  auto* flystick = cmd->add_option("--flystick", o->flystick, "The stylus is this Flystick (id from 0; 6df2 format)")
                       ->check(CLI::Range(0, 63));
  body->excludes(flystick);
  cmd->add_flag("--old-flystick", o->old_flystick, "Send the Flystick in the old 6df format (buttons, no analog values)")
      ->needs(flystick);
  cmd->add_option("--paint-button", o->paint_button, "The Flystick button the hand presses to paint (0 = trigger)")->capture_default_str()
      ->check(CLI::Range(0, 7))
      ->needs(flystick);
  cmd->add_option("--object-body", o->object_body, "A 6d body fixed to the object (the object's reference)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_flag("--ts2", o->ts2, "Send ts2 (epoch seconds, microseconds, latency) instead of ts");
  cmd->add_option("--tip-offset", o->tip_offset, "Stylus body origin to physical tip, body frame, millimetres (X,Y,Z)")
      ->check(finite)
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--faults", o->faults,
                  "Faults: garbage=P,truncate=P (per frame), lose=T[:D], lose-object=T[:D], pause=T[:D] (seconds)");
  auto* scan = cmd->add_option("--scan", o->scan, "Touch N random surface points (registration samples)")->check(unsigned_64());
  cmd->add_option("--lift-fraction", o->lift_fraction, "Share of scan samples taken with the tip lifted")
      ->check(finite)
      ->check(CLI::Range(0.0, 1.0));
  auto* pairs = cmd->add_option("--pairs", o->pairs, "Touch these vertices in turn")->delimiter(',');
  cmd->add_option("--dwell", o->dwell_s, "Seconds each pair vertex is touched")->check(positive_number());
  auto* strokes = cmd->add_option("--strokes", o->strokes, "Follow these strokes (CSV: stroke,x,y,z in mesh units)");
  cmd->add_option("--stroke-speed", o->stroke_speed, "Stroke speed (inches per second)")->check(positive_number());
  auto* pivot = cmd->add_option("--pivot", o->pivot_s, "Pivot the stylus about a divot for this many seconds")
                    ->check(positive_number());
  scan->excludes(pairs)->excludes(strokes)->excludes(pivot);
  pairs->excludes(strokes)->excludes(pivot);
  strokes->excludes(pivot);
  cmd->add_flag("--move-object", o->move_object, "Move the object (with its body) now and then");
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (> 0)")->check(positive_number());
  cmd->add_flag("--exit-when-done", o->exit_when_done, "Stop once the script has been played");

  cmd->callback([o, &emulate] {
    using namespace emulate_dtrack_detail;
    if (!emulate.remaining().empty())
      throw InvalidInput("emulate: unexpected argument '" + emulate.remaining().front() + "' before the device");
    if (o->rate_hz > 1000) throw InvalidInput("--rate: at most 1000 Hz");
    const auto [host, port] = host_and_port(o->to);
    const bool use_flystick = o->flystick >= 0;
    if (!use_flystick && o->object_body == o->stylus_body) {
      throw InvalidInput("--object-body: " + std::to_string(o->object_body) + " is the stylus's body too");
    }

    Mesh mesh = io::read_mesh(o->object);
    const LengthUnit units = o->mesh_units.empty() ? mesh.units : parse_length_unit(o->mesh_units);
    double inches_per_unit = 0;
    if (auto m = metres_per_unit(units)) {
      inches_per_unit = *m / 0.0254;
    } else {
      const double diagonal = bounds(mesh).diagonal();
      if (!(diagonal > 0)) throw InvalidInput(o->object + ": the mesh has no extent");
      inches_per_unit = 8.0 / diagonal;
      std::cerr << "virtual dtrack: mesh units unknown; scaling the object to 8 in across (" << inches_per_unit
                << " in per unit)\n";
    }
    // The virtual world works in inches (as for the virtual Fastrak); DTrack's room frame is in millimetres.
    Similarity inches_from_mm;
    inches_from_mm.scale = 1.0 / tracking::kMmPerInch;
    Similarity mesh_from_tracker_in;
    if (o->placement.empty()) {
      mesh_from_tracker_in = tracking::random_placement(mesh, inches_per_unit, o->seed);
    } else {
      const registration::RegistrationRecord placement = registration::read_registration(o->placement);
      const auto file_m = metres_per_unit(placement.tracker_units);
      Similarity file_from_in;
      file_from_in.scale = file_m ? 0.0254 / *file_m : 1.0;
      mesh_from_tracker_in = placement.mesh_from_tracker * file_from_in;
    }

    // Every frame carries every body: one frame per scan point.
    const tracking::HandScript script = hand_script_from(*o, 1.0 / o->rate_hz);
    tracking::WorldOptions world_options;
    world_options.move_object = o->move_object;
    world_options.seed = o->seed;
    auto world = std::make_shared<const tracking::VirtualWorld>(std::move(mesh), mesh_from_tracker_in, script, world_options);

    tracking::DTrackEmulatorConfig config;
    config.host = host;
    config.port = port;
    config.rate_hz = o->rate_hz;
    config.noise_mm = o->noise_mm;
    config.noise_deg = o->noise_deg;
    config.stylus_kind = use_flystick ? tracking::DTrackStylusKind::flystick : tracking::DTrackStylusKind::body;
    config.stylus_id = use_flystick ? o->flystick : o->stylus_body;
    config.flystick_format = o->old_flystick ? tracking::dtrack::FlystickFormat::old_6df : tracking::dtrack::FlystickFormat::new_6df2;
    config.paint_button = o->paint_button;
    if (o->object_body >= 0) config.object_body_id = o->object_body;
    config.use_ts2 = o->ts2;
    if (!o->tip_offset.empty()) config.stylus_tip_offset_mm = {o->tip_offset[0], o->tip_offset[1], o->tip_offset[2]};
    if (!o->faults.empty()) config.faults = tracking::parse_dtrack_fault_plan(o->faults);
    config.seed = o->seed;
    tracking::DTrackEmulator device(world, config);

    if (!o->truth.empty()) {
      registration::RegistrationRecord truth;
      truth.mesh_from_tracker = mesh_from_tracker_in * inches_from_mm;
      truth.rms = 0;
      truth.rms_mm = 0;
      truth.inlier_fraction = 1;
      truth.iterations = 0;
      truth.converged = true;
      truth.method = "virtual-dtrack-truth";
      truth.tracker_units = LengthUnit::mm;
      truth.mesh_units = units;
      registration::write_registration(truth, o->truth);
    }
    g_dtrack_stop_requested = 0;
    std::signal(SIGINT, request_dtrack_stop);
    std::signal(SIGTERM, request_dtrack_stop);
    device.start();
    std::cerr << "virtual dtrack: sending to " << host << ":" << port << " at " << o->rate_hz << " Hz, stylus "
              << (use_flystick ? "Flystick " + std::to_string(o->flystick) + (o->old_flystick ? " (6df)" : " (6df2)")
                               : "body " + std::to_string(o->stylus_body))
              << (o->object_body >= 0 ? ", object body " + std::to_string(o->object_body) : std::string())
              << (o->truth.empty() ? "" : "; hidden truth in " + o->truth) << "\n";
    const auto start = std::chrono::steady_clock::now();
    while (!g_dtrack_stop_requested) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (o->duration_s > 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= o->duration_s) {
        break;
      }
      if (o->exit_when_done && device.script_finished()) break;
    }
    device.stop();
    const auto stats = device.stats();
    std::cerr << "virtual dtrack: " << stats.frames_sent << " frames sent (" << stats.frames_skipped << " skipped, "
              << stats.frames_paused << " paused, " << stats.garbage_sent << " garbage, " << stats.truncated
              << " truncated, " << stats.send_errors << " send errors)\n";
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  });
}

}  // namespace scanpaint::cli
