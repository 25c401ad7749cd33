#include <algorithm>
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
#include "tracking/virtual_fastrak.h"

namespace scanpaint::cli {
namespace {

volatile std::sig_atomic_t g_stop_requested = 0;
extern "C" void request_stop(int) { g_stop_requested = 1; }

Eigen::Vector3d vector3(const std::vector<double>& v, const char* option) {
  if (v.size() != 3) throw InvalidInput(std::string(option) + " takes X,Y,Z");
  return {v[0], v[1], v[2]};
}

}  // namespace

void add_emulate_command(CLI::App& app) {
  struct Options {
    std::string object, link, truth, placement, strokes, faults, mesh_units;
    std::uint64_t seed = 1;
    double rate_hz = 120, noise_in = 0.03, noise_deg = 0.15, lift_fraction = 0, dwell_s = 0.5, stroke_speed = 3.0;
    double pivot_s = 0, duration_s = 0;
    int baud = 115200;
    std::size_t scan = 0;
    std::vector<std::uint32_t> pairs;
    std::vector<double> tip_offset, factory_tip_offset, distortion;
    bool reference_sensor = false, move_object = false, exit_when_done = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* emulate = app.add_subcommand("emulate", "Emulate a tracker device (known devices: fastrak)");
  // The device is checked here rather than by require_subcommand, whose message does not list the devices.
  emulate->allow_extras();
  emulate->callback([emulate] {
    const std::vector<std::string> extras = emulate->remaining();
    if (!extras.empty()) {
      const auto device = std::find_if(extras.begin(), extras.end(), [](const std::string& a) { return !a.empty() && a[0] != '-'; });
      throw InvalidInput("emulate: unknown device '" + (device == extras.end() ? extras.front() : *device) +
                         "' (known devices: fastrak, vrpn, dtrack, openxr-runtime, projector-touches)");
    }
    if (emulate->get_subcommands().empty()) throw InvalidInput("emulate: name a device (known devices: fastrak, vrpn, dtrack, openxr-runtime, projector-touches)");
  });
  CLI::App* cmd = emulate->add_subcommand(
      "fastrak",
      "A virtual Polhemus FASTRAK on a pseudo-terminal: the object placed in a hidden tracker frame (inches) and a "
      "hand that moves the stylus. Runs until interrupted (or --duration).");
  cmd->add_option("--object", o->object, "The physical object's mesh")->required();
  cmd->add_option("--link", o->link, "Where to link the pseudo-terminal's slave (the driver's port)")->required();
  cmd->add_option("--truth", o->truth, "Write the hidden placement here (REG.json: mesh_from_tracker)");
  cmd->add_option("--seed", o->seed, "Seed of the random placement, the noise and the hand")->check(unsigned_64());
  cmd->add_option("--placement", o->placement, "Place the object by this REG.json instead of at random");
  cmd->add_option("--mesh-units", o->mesh_units, "Units of the mesh (m, cm, mm, in) when the file does not say");
  // Every number is checked finite before its range: CLI11's range checks let NaN through.
  const CLI::Validator finite = finite_number<double>();
  cmd->add_option("--rate", o->rate_hz, "Record rate shared by the active stations (Hz)")
      ->check(positive_number());
  cmd->add_option("--noise-in", o->noise_in, "Position noise, RMS per axis (inches)")
      ->check(non_negative_number());
  cmd->add_option("--noise-deg", o->noise_deg, "Orientation noise, RMS per axis (degrees)")
      ->check(non_negative_number());
  cmd->add_option("--baud", o->baud, "Line rate the device is limited by (0: none)")->check(non_negative_number());
  cmd->add_option("--faults", o->faults, "Faults: garbage=P,drop=P,truncate=P,error=P (per record), disconnect=T[:D], reset=T (seconds)");
  auto* scan = cmd->add_option("--scan", o->scan, "Touch N random surface points (registration samples)")
                   ->check(unsigned_64());
  cmd->add_option("--lift-fraction", o->lift_fraction, "Share of scan samples taken with the tip lifted")
      ->check(finite)
      ->check(CLI::Range(0.0, 1.0));
  auto* pairs = cmd->add_option("--pairs", o->pairs, "Touch these vertices in turn")->delimiter(',');
  cmd->add_option("--dwell", o->dwell_s, "Seconds each pair vertex is touched")->check(positive_number());
  auto* strokes = cmd->add_option("--strokes", o->strokes, "Follow these strokes (CSV: stroke,x,y,z in mesh units)");
  cmd->add_option("--stroke-speed", o->stroke_speed, "Stroke speed (inches per second)")
      ->check(positive_number());
  auto* pivot = cmd->add_option("--pivot", o->pivot_s, "Pivot the stylus about a divot for this many seconds")
                    ->check(positive_number());
  scan->excludes(pairs)->excludes(strokes)->excludes(pivot);
  pairs->excludes(strokes)->excludes(pivot);
  strokes->excludes(pivot);
  cmd->add_flag("--reference-sensor", o->reference_sensor, "A second sensor (station 2) fixed to the object");
  cmd->add_flag("--move-object", o->move_object, "Move the object (with its sensor) now and then");
  cmd->add_option("--tip-offset", o->tip_offset, "Sensor to physical tip, sensor frame, inches (X,Y,Z)")
      ->check(finite)
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--factory-tip-offset", o->factory_tip_offset,
                  "The tip offset the device applies at power-up (default: the physical one)")
      ->check(finite)
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--distortion", o->distortion, "Field distortion near a point: CX,CY,CZ,RADIUS,STRENGTH (inches)")
      ->check(finite)
      ->delimiter(',')
      ->expected(5);
  // Without --duration it runs until interrupted; 0 or less used to mean the same, silently.
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (> 0)")
      ->check(positive_number());
  cmd->add_flag("--exit-when-done", o->exit_when_done, "Stop once the script has been played");

  cmd->callback([o, emulate] {
    // CLI11 runs this before emulate's own callback: refuse stray arguments before running for ever.
    if (!emulate->remaining().empty())
      throw InvalidInput("emulate: unexpected argument '" + emulate->remaining().front() + "' before the device");
    Mesh mesh = io::read_mesh(o->object);
    LengthUnit units = o->mesh_units.empty() ? mesh.units : parse_length_unit(o->mesh_units);
    double inches_per_unit = 0;
    if (auto m = metres_per_unit(units)) {
      inches_per_unit = *m / 0.0254;
    } else {
      const double diagonal = bounds(mesh).diagonal();
      if (!(diagonal > 0)) throw InvalidInput(o->object + ": the mesh has no extent");
      inches_per_unit = 8.0 / diagonal;
      std::cerr << "virtual fastrak: mesh units unknown; scaling the object to 8 in across (" << inches_per_unit
                << " in per unit)\n";
    }
    const Similarity mesh_from_tracker = o->placement.empty() ? tracking::random_placement(mesh, inches_per_unit, o->seed)
                                                              : registration::read_registration(o->placement).mesh_from_tracker;

    const int sensors = o->reference_sensor ? 2 : 1;
    const tracking::HandScript script = hand_script_from(*o, sensors / o->rate_hz);
    tracking::WorldOptions world_options;
    world_options.move_object = o->move_object;
    world_options.seed = o->seed;
    auto world = std::make_shared<const tracking::VirtualWorld>(std::move(mesh), mesh_from_tracker, script, world_options);

    tracking::VirtualFastrakConfig config;
    config.link = o->link;
    config.rate_hz = o->rate_hz;
    config.noise_in = o->noise_in;
    config.noise_deg = o->noise_deg;
    config.baud = o->baud;
    config.reference_sensor = o->reference_sensor;
    config.seed = o->seed;
    if (!o->tip_offset.empty()) config.stylus_tip_offset_in = vector3(o->tip_offset, "--tip-offset");
    if (!o->factory_tip_offset.empty()) config.factory_tip_offset_in = vector3(o->factory_tip_offset, "--factory-tip-offset");
    if (!o->distortion.empty()) {
      tracking::FieldDistortion d;
      d.centre_in = {o->distortion[0], o->distortion[1], o->distortion[2]};
      d.radius_in = o->distortion[3];
      d.strength_in = o->distortion[4];
      config.distortion = d;
    }
    if (!o->faults.empty()) config.faults = tracking::parse_fault_plan(o->faults);

    // The truth goes out before the link appears, so whoever waits for the link can read it.
    if (!o->truth.empty()) {
      registration::RegistrationRecord truth;
      truth.mesh_from_tracker = mesh_from_tracker;
      truth.rms = 0;
      truth.rms_mm = 0;
      truth.inlier_fraction = 1;
      truth.iterations = 0;
      truth.converged = true;
      truth.method = "virtual-fastrak-truth";
      truth.tracker_units = LengthUnit::in;
      truth.mesh_units = units;
      registration::write_registration(truth, o->truth);
    }
    tracking::VirtualFastrak device(world, config);
    g_stop_requested = 0;
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    device.start();
    std::cerr << "virtual fastrak: " << device.slave_path().string() << " linked at " << o->link
              << (o->truth.empty() ? "" : "; hidden truth in " + o->truth) << "\n";
    const auto start = std::chrono::steady_clock::now();
    while (!g_stop_requested) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (o->duration_s > 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= o->duration_s) {
        break;
      }
      if (o->exit_when_done && device.script_time_s() >= 0 && device.script_finished()) break;
    }
    device.stop();
    const auto stats = device.stats();
    std::cerr << "virtual fastrak: " << stats.records_sent << " records sent, " << stats.records_dropped
              << " dropped, " << stats.commands << " commands (" << stats.rejected_commands << " rejected)\n";
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  });
  add_emulate_vrpn_command(*emulate);
  add_emulate_dtrack_command(*emulate);
#ifdef SCANPAINT_HAVE_OPENXR
  add_emulate_openxr_command(*emulate);
#endif
}

}  // namespace scanpaint::cli
