#include <chrono>
#include <cstring>
#include <iomanip>
#include <limits>
#include <unordered_map>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/topology.h"
#include "io/mesh_io.h"

namespace scanpaint::cli {
namespace {

// UV seams: vertices whose corners carry more than one texture coordinate, and edges whose two sides
// (the first two faces that use it) give its ends different texture coordinates; by value, bit for bit.
struct SeamCounts {
  std::size_t vertices = 0;
  std::size_t edges = 0;
};

bool same_uv_bits(const Vec2f& a, const Vec2f& b) { return std::memcmp(a.data(), b.data(), sizeof(Vec2f)) == 0; }

SeamCounts count_seams(const Mesh& mesh) {
  SeamCounts counts;
  if (!mesh.has_uvs()) return counts;
  std::vector<std::uint32_t> first_uv(mesh.vertex_count(), std::numeric_limits<std::uint32_t>::max());
  std::vector<bool> seam(mesh.vertex_count(), false);
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> edge_uvs;  // (low, high) end UVs
  std::unordered_map<std::uint64_t, bool> edge_seam;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[f][k], t = mesh.uv_triangles[f][k];
      if (first_uv[v] == std::numeric_limits<std::uint32_t>::max()) {
        first_uv[v] = t;
      } else if (!seam[v] && !same_uv_bits(mesh.uvs[first_uv[v]], mesh.uvs[t])) {
        seam[v] = true;
        ++counts.vertices;
      }
      const std::uint32_t w = mesh.triangles[f][(k + 1) % 3], s = mesh.uv_triangles[f][(k + 1) % 3];
      if (v == w) continue;
      const bool ordered = v < w;
      const std::uint64_t key = ordered ? (std::uint64_t{v} << 32 | w) : (std::uint64_t{w} << 32 | v);
      const std::pair<std::uint32_t, std::uint32_t> ends = ordered ? std::pair{t, s} : std::pair{s, t};
      const auto [it, inserted] = edge_uvs.try_emplace(key, ends);
      if (!inserted && !edge_seam[key] &&
          (!same_uv_bits(mesh.uvs[it->second.first], mesh.uvs[ends.first]) ||
           !same_uv_bits(mesh.uvs[it->second.second], mesh.uvs[ends.second]))) {
        edge_seam[key] = true;
        ++counts.edges;
      }
    }
  }
  return counts;
}

}  // namespace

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
    io::ReadOptions read_options;
    read_options.progress = &progress;
    read_options.weld = options->weld;
    const Mesh mesh = io::read_mesh(options->mesh, read_options);
    const auto t1 = std::chrono::steady_clock::now();
    const Topology topology = build_topology(mesh);
    const TopologyReport report = analyze_topology(mesh, topology);
    const auto t2 = std::chrono::steady_clock::now();
    const Aabb box = bounds(mesh);
    const double load_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    const double topology_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    const Vec3f lo = box.empty() ? Vec3f::Zero() : box.min;
    const Vec3f hi = box.empty() ? Vec3f::Zero() : box.max;
    const SeamCounts seams = count_seams(mesh);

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
      j["texture_coordinates"] = mesh.uvs.size();
      j["uv_seam_vertices"] = seams.vertices;
      j["uv_seam_edges"] = seams.edges;
      nlohmann::ordered_json textures = nlohmann::ordered_json::array();
      for (std::size_t t = 0; t < mesh.textures.size(); ++t) {
        std::size_t faces = 0;
        for (std::size_t f = 0; f < mesh.face_count(); ++f) faces += mesh.face_texture(f) == t ? 1 : 0;
        textures.push_back({{"name", mesh.textures[t].name},
                            {"width", mesh.textures[t].width},
                            {"height", mesh.textures[t].height},
                            {"faces", faces}});
      }
      j["textures"] = std::move(textures);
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
              << "normals:               " << (mesh.has_normals() ? "yes" : "no") << "\n"
              << "lighting coefficients: " << (mesh.has_materials() ? "yes" : "no") << "\n";
    if (mesh.has_uvs()) {
      std::cout << "texture coordinates:   " << mesh.uvs.size() << " (UV seams: " << seams.vertices << " vertices, "
                << seams.edges << " edges)\n";
    } else {
      std::cout << "texture coordinates:   no\n";
    }
    for (std::size_t t = 0; t < mesh.textures.size(); ++t) {
      std::size_t faces = 0;
      for (std::size_t f = 0; f < mesh.face_count(); ++f) faces += mesh.face_texture(f) == t ? 1 : 0;
      std::cout << "texture " << t << ":" << std::string(t < 10 ? 14 : 13, ' ') << mesh.textures[t].width << " x "
                << mesh.textures[t].height << " " << (mesh.textures[t].name.empty() ? "(unnamed)" : mesh.textures[t].name)
                << ", " << faces << " faces\n";
    }
    std::cout
              << std::fixed << std::setprecision(1) << "load time:             " << load_ms << " ms\n"
              << "topology time:         " << topology_ms << " ms\n";
  });
}

}  // namespace scanpaint::cli
