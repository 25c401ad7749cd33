// `scanpaint emulate vrpn`: a VRPN server on the network playing the virtual world, the same object and hand
// as `emulate fastrak`, in metres, for trying the VRPN path without a tracker.

#include <csignal>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "cli/commands.h"
#include "cli/emulate_script.h"
#include "cli/option_checks.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "registration/registration_file.h"
#include "tracking/vrpn_emulator.h"

namespace scanpaint::cli {
// Named (not anonymous): the emulate commands share unity batches.
namespace emulate_vrpn {

volatile std::sig_atomic_t g_vrpn_stop_requested = 0;
extern "C" void request_vrpn_stop(int) { g_vrpn_stop_requested = 1; }

constexpr double kMetresPerInch = 0.0254;

}  // namespace emulate_vrpn

void add_emulate_vrpn_command(CLI::App& emulate) {
  struct Options {
    std::string object, truth, placement, strokes, faults, mesh_units, port_file;
    std::string address = "127.0.0.1", tracker_name = "Tracker0", button_name = "Button0";
    std::uint64_t seed = 1;
    int port = tracking::vrpn::kDefaultPort, stylus_sensor = 0, object_sensor = -1, paint_button = 0;
    double rate_hz = 120, noise_mm = 0, noise_deg = 0, lift_fraction = 0, dwell_s = 0.5, stroke_speed = 3.0;
    double pivot_s = 0, duration_s = 0;
    std::size_t scan = 0;
    std::vector<std::uint32_t> pairs;
    bool move_object = false, exit_when_done = false, no_lob = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = emulate.add_subcommand(
      "vrpn",
      "A VRPN server (Tracker0 and Button0) playing the virtual world in metres: the object placed in a hidden "
      "tracker frame and a hand that moves the stylus; the stylus tip is one sensor, the object's sensor another. "
      "Connect with Tracker0@tcp://HOST:PORT or Tracker0@HOST:PORT. Runs until interrupted (or --duration).");
  cmd->add_option("--object", o->object, "The physical object's mesh")->required();
  cmd->add_option("--address", o->address, "IPv4 address to listen on (TCP and UDP)");
  cmd->add_option("--port", o->port, "Port (TCP and UDP; 0: the system picks one)")->check(CLI::Range(0, 65535));
  cmd->add_option("--port-file", o->port_file, "Write the port here once listening (for scripts using --port 0)");
  cmd->add_option("--truth", o->truth, "Write the hidden placement here (REG.json: mesh_from_tracker, tracker in metres)");
  cmd->add_option("--seed", o->seed, "Seed of the random placement, the noise and the hand")->check(unsigned_64());
  cmd->add_option("--placement", o->placement, "Place the object by this REG.json (tracker in inches) instead of at random");
  cmd->add_option("--mesh-units", o->mesh_units, "Units of the mesh (m, cm, mm, in) when the file does not say");
  cmd->add_option("--tracker-name", o->tracker_name, "The tracker's device name");
  cmd->add_option("--button-name", o->button_name, "The button device's name (the tracker's own name: one device)");
  cmd->add_option("--stylus-sensor", o->stylus_sensor, "The sensor number of the stylus tip")->check(CLI::Range(0, 65535));
  cmd->add_option("--object-sensor", o->object_sensor, "A sensor fixed to the object, with this number")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--paint-button", o->paint_button, "The button number the hand presses")->check(CLI::Range(0, 255));
  const CLI::Validator finite = finite_number<double>();
  cmd->add_option("--rate", o->rate_hz, "Report cycles per second (Hz)")->check(positive_number());
  cmd->add_option("--noise-mm", o->noise_mm, "Position noise, RMS per axis (mm)")->check(non_negative_number());
  cmd->add_option("--noise-deg", o->noise_deg, "Orientation noise, RMS per axis (degrees)")->check(non_negative_number());
  cmd->add_option("--faults", o->faults,
                  "Faults: garbage=P (per cycle), truncate=P (per report), disconnect=T, pause=T[:D] (seconds)");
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
  cmd->add_flag("--move-object", o->move_object, "Move the object (with its sensor) now and then");
  cmd->add_flag("--no-lob", o->no_lob, "Do not listen on UDP: only tcp:// names can connect");
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (> 0)")->check(positive_number());
  cmd->add_flag("--exit-when-done", o->exit_when_done, "Stop once the script has been played");

  cmd->callback([o, &emulate] {
    if (!emulate.remaining().empty())
      throw InvalidInput("emulate: unexpected argument '" + emulate.remaining().front() + "' before the device");
    Mesh mesh = io::read_mesh(o->object);
    const LengthUnit units = o->mesh_units.empty() ? mesh.units : parse_length_unit(o->mesh_units);
    double inches_per_unit = 0;
    if (auto m = metres_per_unit(units)) {
      inches_per_unit = *m / emulate_vrpn::kMetresPerInch;
    } else {
      const double diagonal = bounds(mesh).diagonal();
      if (!(diagonal > 0)) throw InvalidInput(o->object + ": the mesh has no extent");
      inches_per_unit = 8.0 / diagonal;
      std::cerr << "virtual vrpn: mesh units unknown; scaling the object to 8 in across (" << inches_per_unit
                << " in per unit)\n";
    }
    // The world works in inches, as the Fastrak's does; the server reports metres.
    const Similarity mesh_from_tracker_in = o->placement.empty() ? tracking::random_placement(mesh, inches_per_unit, o->seed)
                                                                 : registration::read_registration(o->placement).mesh_from_tracker;
    const tracking::HandScript script = hand_script_from(*o, 2 / o->rate_hz);
    tracking::WorldOptions world_options;
    world_options.move_object = o->move_object;
    world_options.seed = o->seed;
    auto world = std::make_shared<const tracking::VirtualWorld>(std::move(mesh), mesh_from_tracker_in, script, world_options);

    tracking::VrpnEmulatorConfig config;
    config.address = o->address;
    config.port = static_cast<std::uint16_t>(o->port);
    config.answer_lob = !o->no_lob;
    config.tracker_name = o->tracker_name;
    config.button_name = o->button_name == o->tracker_name ? std::string() : o->button_name;
    config.stylus_sensor = o->stylus_sensor;
    config.object_sensor = o->object_sensor >= 0 ? std::optional<int>(o->object_sensor) : std::nullopt;
    config.paint_button = o->paint_button;
    config.button_count = std::max(2, o->paint_button + 1);
    config.rate_hz = o->rate_hz;
    config.noise_mm = o->noise_mm;
    config.noise_deg = o->noise_deg;
    config.seed = o->seed;
    if (!o->faults.empty()) config.faults = tracking::parse_vrpn_fault_plan(o->faults);
    tracking::VrpnEmulator server(world, config);

    if (!o->truth.empty()) {
      Similarity inches_from_metres;
      inches_from_metres.scale = 1.0 / emulate_vrpn::kMetresPerInch;
      registration::RegistrationRecord truth;
      truth.mesh_from_tracker = mesh_from_tracker_in * inches_from_metres;
      truth.rms = 0;
      truth.rms_mm = 0;
      truth.inlier_fraction = 1;
      truth.iterations = 0;
      truth.converged = true;
      truth.method = "virtual-vrpn-truth";
      truth.tracker_units = LengthUnit::m;
      truth.mesh_units = units;
      registration::write_registration(truth, o->truth);
    }
    if (!o->port_file.empty()) {
      std::ofstream out(o->port_file);
      out << server.port() << "\n";
      if (!out) throw IoError(o->port_file, "cannot write the port");
    }
    emulate_vrpn::g_vrpn_stop_requested = 0;
    std::signal(SIGINT, emulate_vrpn::request_vrpn_stop);
    std::signal(SIGTERM, emulate_vrpn::request_vrpn_stop);
    server.start();
    const std::string at = o->address + ":" + std::to_string(server.port());
    std::cerr << "virtual vrpn: " << o->tracker_name << " (sensor " << o->stylus_sensor << " the stylus tip"
              << (config.object_sensor ? ", sensor " + std::to_string(*config.object_sensor) + " on the object" : "")
              << ") and " << (config.button_name.empty() ? o->tracker_name : config.button_name) << " (button "
              << o->paint_button << ") at " << at << "; connect with " << o->tracker_name << "@tcp://" << at
              << (config.answer_lob ? " or " + o->tracker_name + "@" + at : "")
              << (o->truth.empty() ? "" : "; hidden truth in " + o->truth) << "\n";
    const auto start = std::chrono::steady_clock::now();
    while (!emulate_vrpn::g_vrpn_stop_requested) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (o->duration_s > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= o->duration_s) {
        break;
      }
      if (o->exit_when_done && server.script_time_s() >= 0 && server.script_finished()) break;
    }
    server.stop();
    const auto stats = server.stats();
    std::cerr << "virtual vrpn: " << stats.connections << " connections, " << stats.reports_sent << " reports, "
              << stats.button_changes << " button changes, " << stats.pings << " pings\n";
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  });
}

}  // namespace scanpaint::cli
