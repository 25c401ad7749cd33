#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "core/errors.h"
#include "core/units.h"
#include "tracking/pivot_calibration.h"
#include "tracking/pose_log.h"

namespace scanpaint::cli {

void add_calibrate_tip_command(CLI::App& app) {
  struct Options {
    std::string poses, units = "in";
    int station = 1;
    bool pressed_only = false, no_trim = false;
    std::vector<double> current_offset;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate-tip",
      "Stylus tip offset by pivoting: least squares over poses taken while the tip stays in a divot. Prints JSON.");
  cmd->add_option("--poses", o->poses, "POSES.csv recorded while pivoting")->required();
  cmd->add_option("--station", o->station, "Use this station's samples");
  cmd->add_flag("--pressed-only", o->pressed_only, "Use only samples taken with the button held");
  cmd->add_flag("--no-trim", o->no_trim, "Keep every pose (no rejection of slipped ones)");
  cmd->add_option("--current-offset", o->current_offset,
                  "The tip offset the device applied while recording (X,Y,Z); the result includes it")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--units", o->units, "Units of the log (in, cm, mm, m), for rms_mm");
  cmd->callback([o] {
    const LengthUnit units = parse_length_unit(o->units);
    std::vector<tracking::PoseSample> all = tracking::read_pose_log(o->poses);
    std::vector<tracking::PoseSample> poses;
    for (const auto& s : all) {
      if (s.station == o->station && (!o->pressed_only || s.pressed)) poses.push_back(s);
    }
    if (poses.empty()) {
      throw InvalidInput(o->poses + ": no samples of station " + std::to_string(o->station) +
                         (o->pressed_only ? " with the button held" : ""));
    }
    tracking::PivotOptions options;
    if (o->no_trim) options.max_trim_rounds = 0;
    const tracking::PivotResult r = tracking::calibrate_pivot(poses, options);
    Eigen::Vector3d offset = r.tip_offset;
    if (!o->current_offset.empty()) offset += Eigen::Vector3d(o->current_offset[0], o->current_offset[1], o->current_offset[2]);
    nlohmann::ordered_json j;
    j["tip_offset"] = {offset.x(), offset.y(), offset.z()};
    j["pivot"] = {r.pivot.x(), r.pivot.y(), r.pivot.z()};
    j["units"] = to_string(units);
    j["rms"] = r.rms;
    if (auto m = metres_per_unit(units)) j["rms_mm"] = r.rms * *m * 1000.0;
    j["max_residual"] = r.max_residual;
    j["poses"] = r.poses;
    j["used"] = r.used;
    j["rotation_span_deg"] = r.rotation_span_deg;
    j["conditioning"] = r.conditioning;
    std::cout << j.dump(2) << "\n";
  });
}

}  // namespace scanpaint::cli
