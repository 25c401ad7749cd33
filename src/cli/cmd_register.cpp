#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "registration/horn.h"
#include "registration/register.h"

namespace scanpaint::cli {

void add_register_command(CLI::App& app) {
  struct Options {
    std::string mesh, samples, pairs, output;
    std::string tracker_units = "in";
    std::string mesh_units;
    bool accept_ambiguous = false;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd =
      app.add_subcommand("register",
                         "Register stylus samples (tracker space) to a mesh: Horn's method from pairs or automatic "
                         "alignment, then ICP; writes mesh_from_tracker and the quality report as REG.json");
  const std::vector<std::string> units{"in", "cm", "mm", "m"};
  cmd->add_option("--mesh", options->mesh, "The scanned mesh (.ply .obj .off .stl .glb)")->required();
  cmd->add_option("--samples", options->samples, "Stylus samples in tracker units: a point cloud (vertex-only PLY)")
      ->required();
  cmd->add_option("--pairs", options->pairs,
                  "Correspondence pairs, CSV with header 'vertex,tx,ty,tz' or 'mx,my,mz,tx,ty,tz'");
  cmd->add_option("--tracker-units", options->tracker_units, "Units of the tracker (default: in)")
      ->check(CLI::IsMember(units));
  cmd->add_option("--mesh-units", options->mesh_units, "Units of the mesh (default: the file's, when it says)")
      ->check(CLI::IsMember(units));
  cmd->add_option("-o,--output", options->output, "REG.json to write")->required();
  cmd->add_flag("--accept-ambiguous", options->accept_ambiguous,
                "Without pairs, write the best guess even when several orientations fit about equally well (a "
                "symmetric object); REG.json then says ambiguous, with the confidence");
  cmd->callback([options] {
    const auto now = [] { return std::chrono::steady_clock::now(); };
    const auto ms_since = [&](std::chrono::steady_clock::time_point t) {
      return std::chrono::duration<double, std::milli>(now() - t).count();
    };
    TerminalProgress progress;
    io::ReadOptions read_options;
    read_options.progress = &progress;
    const Mesh mesh = io::read_mesh(options->mesh, read_options);
    const Mesh sample_cloud = io::read_mesh(options->samples, read_options);
    std::vector<Vec3d> samples;
    samples.reserve(sample_cloud.positions.size());
    for (const Vec3f& p : sample_cloud.positions) samples.push_back(p.cast<double>());

    std::vector<registration::CorrespondencePair> pairs;
    if (!options->pairs.empty()) {
      pairs = registration::read_pairs_csv(options->pairs, mesh);
      if (pairs.size() < 3) {
        throw IoError(options->pairs, "found " + std::to_string(pairs.size()) +
                                          " pairs; Horn's method needs at least 3 (well spread, not on one line)");
      }
      // Degenerate pairs are a problem of this file: say so under its name.
      std::vector<Vec3d> tracker, on_mesh;
      for (const registration::CorrespondencePair& p : pairs) {
        tracker.push_back(p.tracker);
        on_mesh.push_back(p.mesh);
      }
      try {
        (void)registration::horn_similarity(tracker, on_mesh);
      } catch (const InvalidInput& e) {
        throw IoError(options->pairs, e.what());
      }
    }

    registration::RegisterOptions register_options;
    register_options.tracker_units = parse_length_unit(options->tracker_units);
    register_options.mesh_units = options->mesh_units.empty() ? mesh.units : parse_length_unit(options->mesh_units);
    register_options.icp.progress = &progress;
    register_options.coarse.progress = &progress;

    const auto index_start = now();
    const registration::Registrar registrar(mesh);
    const double index_ms = ms_since(index_start);
    register_options.accept_ambiguous = options->accept_ambiguous;
    registration::RegistrationRecord record;
    try {
      record = registration::register_samples(registrar, samples, pairs, register_options);
    } catch (const registration::AmbiguousAlignment& e) {
      throw registration::AmbiguousAlignment(std::string(e.what()) + " (--pairs), or pass --accept-ambiguous to write the best "
                               "guess; nothing was written");
    }
    record.timings_ms["index"] = index_ms;
    registration::write_registration(record, options->output);

    std::cout.precision(4);
    std::cout << "registered " << samples.size() << " samples to " << options->mesh << " (" << record.method
              << "): rms " << record.rms << " " << to_string(record.tracker_units);
    if (std::isfinite(record.rms_mm)) std::cout << " (" << record.rms_mm << " mm)";
    std::cout << ", inliers " << 100.0 * record.inlier_fraction << "%, " << record.iterations << " iterations"
              << (record.converged ? "" : " (not converged)");
    if (record.confidence) std::cout << ", confidence " << *record.confidence;
    if (record.ambiguous) std::cout << " (ambiguous: the best guess, accepted)";
    if (record.rejected_samples > 0) std::cout << ", " << record.rejected_samples << " samples left out";
    std::cout << "; wrote " << options->output << "\n";
    for (const std::string& warning : record.warnings) std::cerr << "scanpaint: warning: " << warning << "\n";
  });
}

}  // namespace scanpaint::cli
