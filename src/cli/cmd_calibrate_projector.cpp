// `scanpaint calibrate-projector`: a projector's intrinsics, distortion and pose from stylus touches; and
// `scanpaint emulate projector-touches`: the touches of a virtual projector, for trying it without one.
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/option_checks.h"
#include "core/errors.h"
#include "core/text.h"
#include "core/units.h"
#include "io/mesh_io.h"
#include "projector/calibration.h"
#include "projector/projector_file.h"
#include "projector/touches_csv.h"
#include "projector/virtual_projector.h"
#ifdef SCANPAINT_HAVE_TRACKING
#include "registration/registration_file.h"
#include "tracking/virtual_world.h"
#endif

namespace scanpaint::cli {

void add_calibrate_projector_command(CLI::App& app) {
  struct Options {
    std::string touches, output, tracker_units = "in";
    int width = 0, height = 0;
    bool fix_distortion = false, keep_outliers = false;
    double outlier_k = 3.5;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate-projector",
      "Projector intrinsics, distortion and pose in tracker space from stylus touches of its crosshairs");
  cmd->add_option("--touches", o->touches, "TOUCHES.csv: a header x,y,z,u,v, then the tip (tracker units) and the pixel")
      ->required();
  cmd->add_option("--width", o->width, "The projector's width in pixels")->required()->check(CLI::Range(1, 65536));
  cmd->add_option("--height", o->height, "The projector's height in pixels")->required()->check(CLI::Range(1, 65536));
  cmd->add_option("-o,--output", o->output, "PROJECTOR.json to write")->required();
  cmd->add_option("--tracker-units", o->tracker_units, "Units of the touches (in, cm, mm, m), for the error in mm")
      ->check(CLI::IsMember({"in", "cm", "mm", "m"}));
  cmd->add_flag("--fix-distortion", o->fix_distortion, "Hold the lens distortion at 0");
  cmd->add_flag("--keep-outliers", o->keep_outliers, "Use every touch (no outlier rejection)");
  cmd->add_option("--outlier-k", o->outlier_k, "Outliers err by more than this many times the robust noise")
      ->check(positive_number());
  cmd->callback([o] {
    const std::vector<projector::Touch> touches = projector::read_touches_csv(o->touches);
    projector::CalibrationOptions options;
    options.tracker_units = parse_length_unit(o->tracker_units);
    options.fix_distortion = o->fix_distortion;
    options.reject_outliers = !o->keep_outliers;
    options.outlier_k = o->outlier_k;
    projector::CalibrationResult r;
    try {
      r = projector::calibrate_projector(touches, o->width, o->height, options);
    } catch (const InvalidInput& e) {
      throw InvalidInput(o->touches + ": " + e.what());
    }
    projector::ProjectorRecord record;
    record.model = r.model;
    record.rms_px = r.rms_px;
    record.rms_mm = r.rms_mm;
    record.tracker_units = options.tracker_units;
    record.touches = r.touches;
    record.inliers = r.inliers;
    record.warnings = r.warnings;
    projector::write_projector(record, o->output);
    std::cout << "rms " << format_number(r.rms_px) << " px (" << format_number(r.rms_mm) << " mm on the object), "
              << r.inliers << " of " << r.touches << " touches inliers; fx " << format_number(r.model.fx, 6) << ", fy "
              << format_number(r.model.fy, 6) << ", principal point (" << format_number(r.model.cx, 6) << ", "
              << format_number(r.model.cy, 6) << ")\n";
    for (std::size_t i = 0; i < touches.size(); ++i) {
      if (!r.inlier[i]) std::cout << "outlier: touch " << i + 1 << " (" << format_number(r.errors_px[i]) << " px)\n";
    }
    for (const std::string& w : r.warnings) std::cerr << "warning: " << w << "\n";
  });
}

#ifdef SCANPAINT_HAVE_TRACKING
void add_emulate_projector_command(CLI::App& emulate_command) {
  CLI::App* emulate = &emulate_command;
  struct Options {
    std::string object, registration, mesh_units, output, truth;
    int width = 1920, height = 1080;
    std::size_t touches = 30;
    double noise_in = 0.03, fill = 0.85;
    std::uint64_t seed = 1;
    bool backdrop = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = emulate->add_subcommand(
      "projector-touches",
      "A virtual projector with hidden intrinsics, distortion and pose looking at the object: writes the touches "
      "a user would make on its crosshairs (TOUCHES.csv, tracker inches) and, with --truth, the hidden projector");
  cmd->add_option("--object", o->object, "The physical object's mesh")->required();
  cmd->add_option("--registration", o->registration,
                  "REG.json placing the object in tracker space (default: a random placement, as emulate fastrak)");
  cmd->add_option("--mesh-units", o->mesh_units, "Units of the mesh (m, cm, mm, in) when the file does not say")
      ->check(CLI::IsMember({"in", "cm", "mm", "m"}));
  cmd->add_option("-o,--output", o->output, "TOUCHES.csv to write")->required();
  cmd->add_option("--truth", o->truth, "Write the hidden projector here (PROJECTOR.json)");
  cmd->add_option("--width", o->width, "Projector width in pixels")->check(CLI::Range(16, 16384));
  cmd->add_option("--height", o->height, "Projector height in pixels")->check(CLI::Range(16, 16384));
  cmd->add_option("--touches", o->touches, "Touches to make (spread over the lit crosshairs)")->check(CLI::Range(1, 10000));
  cmd->add_option("--noise-in", o->noise_in, "RMS of each touch's 3-D error (inches; the Fastrak's is 0.03)")
      ->check(non_negative_number());
  cmd->add_option("--fill", o->fill, "Share of the image height the object fills")
      ->check(finite_number<double>())
      ->check(CLI::Range(0.05, 4.0));
  cmd->add_option("--seed", o->seed, "Seed of the hidden projector, the touches and the noise")->check(unsigned_64());
  cmd->add_flag("--backdrop", o->backdrop, "Put a wall behind the object (touches on it too, as on a real room's)");
  cmd->callback([o, emulate] {
    if (!emulate->remaining().empty())
      throw InvalidInput("emulate: unexpected argument '" + emulate->remaining().front() + "' before the device");
    const Mesh mesh = io::read_mesh(o->object);
    Similarity mesh_from_tracker;
    if (!o->registration.empty()) {
      mesh_from_tracker = registration::read_registration(o->registration).mesh_from_tracker;
    } else {
      const LengthUnit units = o->mesh_units.empty() ? mesh.units : parse_length_unit(o->mesh_units);
      const std::optional<double> metres = metres_per_unit(units);
      if (!metres) throw InvalidInput(o->object + ": the mesh's units are unknown: give --mesh-units or --registration");
      mesh_from_tracker = tracking::random_placement(mesh, *metres / 0.0254, o->seed);
    }
    const Similarity tracker_from_mesh = mesh_from_tracker.inverse();
    Mesh scene;
    scene.positions.reserve(mesh.positions.size());
    for (const Vec3f& p : mesh.positions) scene.positions.push_back(tracker_from_mesh.apply(p.cast<double>()).cast<float>());
    scene.triangles = mesh.triangles;
    projector::VirtualProjectorOptions projector_options;
    projector_options.width = o->width;
    projector_options.height = o->height;
    projector_options.fill = o->fill;
    projector_options.seed = o->seed;
    const projector::ProjectorModel truth = projector::random_projector(scene, projector_options);
    if (o->backdrop) projector::add_backdrop(scene, truth);
    projector::TouchOptions touch_options;
    touch_options.count = o->touches;
    touch_options.noise = o->noise_in;
    touch_options.seed = o->seed;
    const projector::VirtualTouches v = projector::virtual_touches(scene, truth, touch_options);
    if (v.touches.empty()) throw InvalidInput(o->object + ": no crosshair of the virtual projector lands on the object");
    projector::write_touches_csv(v.touches, o->output);
    if (!o->truth.empty()) {
      projector::ProjectorRecord record;
      record.model = truth;
      record.tracker_units = LengthUnit::in;
      record.touches = v.touches.size();
      record.inliers = v.touches.size();
      projector::write_projector(record, o->truth);
    }
    std::cerr << "virtual projector: " << v.touches.size() << " touches of " << v.lit_points.size()
              << " crosshairs landing on the object\n";
  });
}
#endif

}  // namespace scanpaint::cli
