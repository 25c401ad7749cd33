// `scanpaint emulate openxr-runtime`: writes the test OpenXR runtime's manifest and a motion file of the
// virtual world (tracking/openxr_motion.h), so that `XR_RUNTIME_JSON=DIR/runtime.json scanpaint ...` reads an
// OpenXR stylus without a headset. Nothing keeps running: the runtime plays the file whenever a program
// loads it through the OpenXR loader (its clock starts at that program's first session).

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/emulate_script.h"
#include "cli/option_checks.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "registration/registration_file.h"
#include "tracking/openxr_motion.h"
#include "tracking/openxr_source.h"

namespace scanpaint::cli {
namespace emulate_openxr_detail {

double parse_seconds(const std::string& text, const std::string& what) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v) || v < 0)
    throw InvalidInput(what + ": '" + text + "' is not a time in seconds (0 or more)");
  return v;
}

// "FROM:TO" in seconds.
std::pair<double, double> parse_span(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw InvalidInput("--lost: '" + text + "' is not FROM:TO (seconds)");
  const double from = parse_seconds(text.substr(0, colon), "--lost");
  const double to = parse_seconds(text.substr(colon + 1), "--lost");
  if (!(to > from)) throw InvalidInput("--lost: '" + text + "' ends before it starts");
  return {from, to};
}

// "T:KIND" or "T:KIND:RECOVER", KIND stopping, exiting or loss_pending.
tracking::OpenXrMotionFault parse_fault(const std::string& text) {
  const auto first = text.find(':');
  if (first == std::string::npos) throw InvalidInput("--fault: '" + text + "' is not T:KIND[:RECOVER_S]");
  const auto second = text.find(':', first + 1);
  tracking::OpenXrMotionFault f;
  f.at_s = parse_seconds(text.substr(0, first), "--fault");
  const std::string kind = text.substr(first + 1, second == std::string::npos ? std::string::npos : second - first - 1);
  if (kind == "stopping") f.kind = tracking::OpenXrFaultKind::stopping;
  else if (kind == "exiting") f.kind = tracking::OpenXrFaultKind::exiting;
  else if (kind == "loss_pending") f.kind = tracking::OpenXrFaultKind::loss_pending;
  else throw InvalidInput("--fault: unknown kind '" + kind + "' (stopping, exiting, loss_pending)");
  if (second != std::string::npos) f.recover_s = parse_seconds(text.substr(second + 1), "--fault");
  return f;
}

}  // namespace emulate_openxr_detail

void add_emulate_openxr_command(CLI::App& emulate) {
  struct Options {
    std::string object, out, truth, placement, strokes, mesh_units, runtime_library;
    std::string stylus = "controller", hand = "right", profile = "index", role = "handheld_object", object_role;
    std::uint64_t seed = 1;
    double rate_hz = 240, duration_s = 0, dwell_s = 0.5, stroke_speed = 3.0, pivot_s = 0, lift_fraction = 0;
    std::size_t scan = 0;
    std::vector<std::uint32_t> pairs;
    std::vector<std::string> lost, faults, without;
    bool move_object = false;
  };
  auto o = std::make_shared<Options>();
#ifdef SCANPAINT_OPENXR_TEST_RUNTIME_PATH
  o->runtime_library = SCANPAINT_OPENXR_TEST_RUNTIME_PATH;
#endif
  CLI::App* cmd = emulate.add_subcommand(
      "openxr-runtime",
      "Write a test OpenXR runtime's manifest and the virtual world's motion into --out, for "
      "XR_RUNTIME_JSON=OUT/runtime.json: the object placed in a hidden frame (metres), a hand that moves the stylus "
      "(a controller, a VIVE tracker or the MX Ink), optionally a VIVE tracker on the object.");
  cmd->add_option("--object", o->object, "The physical object's mesh")->required();
  cmd->add_option("--out", o->out, "Directory for runtime.json and motion.txt (created)")->required();
  cmd->add_option("--truth", o->truth, "Write the hidden placement here (REG.json: mesh_from_tracker, tracker in m)");
  cmd->add_option("--seed", o->seed, "Seed of the random placement and the hand")->check(unsigned_64());
  cmd->add_option("--placement", o->placement, "Place the object by this REG.json instead of at random");
  cmd->add_option("--mesh-units", o->mesh_units, "Units of the mesh (m, cm, mm, in) when the file does not say");
  cmd->add_option("--runtime-library", o->runtime_library, "The test runtime library the manifest names")
      ->capture_default_str();
  cmd->add_option("--stylus", o->stylus, "controller, vive-tracker or mx-ink")->capture_default_str();
  cmd->add_option("--hand", o->hand, "The hand holding the controller or MX Ink (left, right)")->capture_default_str();
  cmd->add_option("--profile", o->profile, "The controller's interaction profile: simple, index or touch")
      ->capture_default_str();
  cmd->add_option("--role", o->role, "The stylus tracker's role (vive-tracker)")->capture_default_str();
  cmd->add_option("--object-role", o->object_role, "A VIVE tracker on the object at this role (e.g. waist)");
  cmd->add_option("--rate", o->rate_hz, "Frames per second of the motion")->check(positive_number());
  cmd->add_option("--duration", o->duration_s, "Seconds of motion (default: the script plus 0.5 s)")
      ->check(positive_number());
  auto* scan = cmd->add_option("--scan", o->scan, "Touch N random surface points")->check(unsigned_64());
  cmd->add_option("--lift-fraction", o->lift_fraction, "Share of scan samples taken with the tip lifted")
      ->check(finite_number<double>())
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
  cmd->add_flag("--move-object", o->move_object, "Move the object (with its tracker) now and then");
  cmd->add_option("--lost", o->lost, "Tracking lost (VALID bits off) from FROM to TO seconds; repeatable");
  cmd->add_option("--fault", o->faults, "A session fault T:KIND[:RECOVER_S], KIND stopping, exiting or loss_pending");
  cmd->add_option("--without-extension", o->without, "The runtime does not offer this extension; repeatable");

  cmd->callback([o, &emulate] {
    using namespace emulate_openxr_detail;
    if (!emulate.remaining().empty())
      throw InvalidInput("emulate: unexpected argument '" + emulate.remaining().front() + "' before the device");
    if (o->runtime_library.empty())
      throw InvalidInput("--runtime-library: this build has no test runtime; name its library");
    if (!std::filesystem::exists(o->runtime_library))
      throw InvalidInput("--runtime-library: " + o->runtime_library + " does not exist");
    if (o->rate_hz > 2000) throw InvalidInput("--rate: at most 2000 frames per second");

    tracking::OpenXrWorldOptions options;
    options.rate_hz = o->rate_hz;
    options.duration_s = o->duration_s;
    if (o->hand != "left" && o->hand != "right") throw InvalidInput("--hand: '" + o->hand + "' is not left or right");
    const std::string hand = "/user/hand/" + o->hand;
    if (o->stylus == "controller") {
      options.stylus_user_path = hand;
      if (o->profile == "simple") options.stylus_profile = "/interaction_profiles/khr/simple_controller";
      else if (o->profile == "index") options.stylus_profile = "/interaction_profiles/valve/index_controller";
      else if (o->profile == "touch") options.stylus_profile = "/interaction_profiles/oculus/touch_controller";
      else throw InvalidInput("--profile: '" + o->profile + "' is not simple, index or touch");
    } else if (o->stylus == "mx-ink") {
      options.stylus_user_path = hand;
      options.stylus_profile = "/interaction_profiles/logitech/mx_ink_stylus_logitech";
    } else if (o->stylus == "vive-tracker") {
      if (!tracking::is_vive_tracker_role(o->role)) throw InvalidInput("--role: '" + o->role + "' is not a VIVE tracker role");
      options.stylus_user_path = "/user/vive_tracker_htcx/role/" + o->role;
      options.stylus_profile = "/interaction_profiles/htc/vive_tracker_htcx";
    } else {
      throw InvalidInput("--stylus: '" + o->stylus + "' is not controller, vive-tracker or mx-ink");
    }
    if (!o->object_role.empty()) {
      if (!tracking::is_vive_tracker_role(o->object_role))
        throw InvalidInput("--object-role: '" + o->object_role + "' is not a VIVE tracker role");
      if (o->stylus == "vive-tracker" && o->object_role == o->role)
        throw InvalidInput("--object-role: '" + o->object_role + "' is the stylus tracker's role too");
      options.object_role = o->object_role;
    }
    for (const std::string& span : o->lost) options.lost_spans.push_back(parse_span(span));
    for (const std::string& fault : o->faults) options.faults.push_back(parse_fault(fault));
    if (!o->without.empty()) {
      std::vector<std::string> offered;
      for (const char* e : {"XR_MND_headless", "XR_KHR_convert_timespec_time", "XR_HTCX_vive_tracker_interaction",
                            "XR_LOGITECH_mx_ink_stylus_interaction"})
        if (std::find(o->without.begin(), o->without.end(), e) == o->without.end()) offered.emplace_back(e);
      options.extensions = offered;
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
      std::cerr << "openxr runtime: mesh units unknown; scaling the object to 8 in across (" << inches_per_unit
                << " in per unit)\n";
    }
    // The virtual world works in inches (as for the virtual Fastrak); the OpenXR space is in metres.
    Similarity inches_from_m;
    inches_from_m.scale = 1.0 / 0.0254;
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

    const tracking::HandScript script = hand_script_from(*o, 2.0 / o->rate_hz);  // two frames per scan point
    tracking::WorldOptions world_options;
    world_options.move_object = o->move_object;
    world_options.seed = o->seed;
    const tracking::VirtualWorld world(std::move(mesh), mesh_from_tracker_in, script, world_options);
    if (script.kind == tracking::HandScript::Kind::idle && o->duration_s <= 0) options.duration_s = 10;

    const std::filesystem::path dir = o->out;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError(dir, "cannot create the directory: " + ec.message());
    const tracking::OpenXrMotion motion = tracking::openxr_motion_from_world(world, options);
    tracking::write_openxr_motion(motion, dir / "motion.txt");
    tracking::write_openxr_runtime_manifest(dir / "runtime.json", o->runtime_library, dir / "motion.txt");
    if (!o->truth.empty()) {
      registration::RegistrationRecord truth;
      truth.mesh_from_tracker = mesh_from_tracker_in * inches_from_m;
      truth.rms = 0;
      truth.rms_mm = 0;
      truth.inlier_fraction = 1;
      truth.iterations = 0;
      truth.converged = true;
      truth.method = "openxr-test-runtime-truth";
      truth.tracker_units = LengthUnit::m;
      truth.mesh_units = units;
      registration::write_registration(truth, o->truth);
    }
    const double seconds = motion.frames.empty() ? 0 : motion.frames.back().t_s;
    std::cerr << "openxr runtime: " << motion.frames.size() << " frames (" << seconds << " s) of "
              << options.stylus_user_path << " (" << options.stylus_profile << ")"
              << (options.object_role ? ", object tracker " + *options.object_role : std::string()) << " in "
              << (dir / "motion.txt").string() << "\n";
    // The one line on stdout: what to put in front of the command that reads it.
    std::cout << "XR_RUNTIME_JSON=" << std::filesystem::absolute(dir / "runtime.json").string() << "\n";
  });
}

}  // namespace scanpaint::cli
