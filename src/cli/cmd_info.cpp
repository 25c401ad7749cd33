#include <chrono>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/topology.h"
#include "io/mesh_io.h"

namespace scanpaint::cli {

void add_info_command(CLI::App& app) {
  struct Options {
    std::string mesh;
    bool json = false;
    bool weld = false;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a mesh: counts, topology, bounds, colours");
  cmd->add_option("MESH", options->mesh, "Mesh file (.ply .obj .off .stl .glb)")->required();
  cmd->add_flag("--json", options->json, "Print one JSON object instead of text");
  cmd->add_flag("--weld", options->weld,
                "Merge vertices at exactly the same position first (renumbers vertices; for GLB that splits corners)");
  cmd->callback([options] {
    TerminalProgress progress;
    const auto t0 = std::chrono::steady_clock::now();
    ReadOptions read_options;
    read_options.progress = &progress;
    read_options.weld = options->weld;
    const Mesh mesh = read_mesh(options->mesh, read_options);
    const auto t1 = std::chrono::steady_clock::now();
    const Topology topology = build_topology(mesh);
    const TopologyReport report = analyze_topology(mesh, topology);
    const auto t2 = std::chrono::steady_clock::now();
    const Aabb box = bounds(mesh);
    const double load_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    const double topology_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    const Vec3f lo = box.empty() ? Vec3f::Zero() : box.min;
    const Vec3f hi = box.empty() ? Vec3f::Zero() : box.max;

    if (options->json) {
      nlohmann::ordered_json j;
      j["file"] = options->mesh;
      j["vertices"] = report.vertices;
      j["faces"] = report.faces;
      j["unreferenced_vertices"] = report.unreferenced_vertices;
      j["edges"] = report.edges;
      j["components"] = report.components_with_faces;
      j["components_including_isolated_vertices"] = report.components;
      j["boundary_edges"] = report.boundary_edges;
      j["nonmanifold_edges"] = report.nonmanifold_edges;
      j["degenerate_faces"] = report.degenerate_faces;
      j["duplicate_faces"] = report.duplicate_faces;
      j["bounds_min"] = {lo.x(), lo.y(), lo.z()};
      j["bounds_max"] = {hi.x(), hi.y(), hi.z()};
      j["diagonal"] = box.diagonal();
      j["units"] = to_string(mesh.units);
      // The file's coordinates are the bounds above plus this (a survey-scale file moved to a local origin).
      j["global_shift"] = {mesh.global_shift.x(), mesh.global_shift.y(), mesh.global_shift.z()};
      j["colors"] = mesh.has_colors();
      j["normals"] = mesh.has_normals();
      j["materials"] = mesh.has_materials();
      j["load_ms"] = load_ms;
      j["topology_ms"] = topology_ms;
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::cout << "file:                  " << options->mesh << "\n"
              << "vertices:              " << report.vertices << "\n"
              << "faces:                 " << report.faces << "\n"
              << "unreferenced vertices: " << report.unreferenced_vertices << "\n"
              << "edges:                 " << report.edges << "\n"
              << "components:            " << report.components_with_faces << " (with faces)\n"
              << "boundary edges:        " << report.boundary_edges << "\n"
              << "non-manifold edges:    " << report.nonmanifold_edges << "\n"
              << "degenerate faces:      " << report.degenerate_faces << "\n"
              << "duplicate faces:       " << report.duplicate_faces << "\n"
              << std::setprecision(6) << "bounds:                (" << lo.x() << ", " << lo.y() << ", " << lo.z()
              << ") .. (" << hi.x() << ", " << hi.y() << ", " << hi.z() << ") " << to_string(mesh.units) << "\n"
              << "diagonal:              " << box.diagonal() << " " << to_string(mesh.units) << "\n";
    if (mesh.global_shift != Vec3d::Zero()) {
      std::cout << std::setprecision(17) << "global shift:          (" << mesh.global_shift.x() << ", "
                << mesh.global_shift.y() << ", " << mesh.global_shift.z()
                << ") (file coordinates = bounds + shift; written back on export)\n"
                << std::setprecision(6);
    }
    std::cout
              << "colours:               " << (mesh.has_colors() ? "yes" : "no") << "\n"
              << "colours:               " << (mesh.has_colors() ? "yes" : "no") << "\n"
              << "normals:               " << (mesh.has_normals() ? "yes" : "no") << "\n"
              << "lighting coefficients: " << (mesh.has_materials() ? "yes" : "no") << "\n"
              << std::fixed << std::setprecision(1) << "load time:             " << load_ms << " ms\n"
              << "topology time:         " << topology_ms << " ms\n";
  });
}

}  // namespace scanpaint::cli
