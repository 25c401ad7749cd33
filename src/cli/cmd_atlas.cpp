#include <chrono>
#include <iomanip>
#include <iostream>

#include "atlas/atlas.h"
#include "atlas/bake.h"
#include "cli/commands.h"
#include "cli/option_checks.h"
#include "cli/progress_bar.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "io/texture_files.h"

namespace scanpaint::cli {

void add_atlas_command(CLI::App& app) {
  struct Options {
    std::string input, output;
    double texel_size = 0;
    int gutter = 2;
    double max_cone = 60, max_crease = 60;
    bool no_bake = false;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "atlas", "Give a mesh an automatic UV atlas (charts, conformal flattening, packing) and bake its colour");
  cmd->add_option("IN", options->input, "Input mesh")->required();
  cmd->add_option("OUT", options->output, "Output mesh with texture coordinates (and the baked texture)")->required();
  cmd->add_option("--texel-size", options->texel_size, "Mesh units per texel; sets the texture size")
      ->required()
      ->check(positive_number());
  cmd->add_option("--gutter", options->gutter, "Empty texels between charts and at the texture's edges")
      ->check(CLI::Range(0, 64));
  cmd->add_option("--max-cone", options->max_cone, "Largest angle (degrees) of a face normal from its chart's mean")
      ->check(CLI::Range(1.0, 180.0));
  cmd->add_option("--max-crease", options->max_crease, "Charts do not grow across edges sharper than this (degrees)")
      ->check(CLI::Range(1.0, 180.0));
  cmd->add_flag("--no-bake", options->no_bake,
                "Write the UVs only: no texture from the vertex colours (or the input's texture)");
  cmd->callback([options] {
    io::format_from_extension(options->output);  // an unknown output format is refused before any work
    TerminalProgress progress;
    io::ReadOptions read_options;
    read_options.progress = &progress;
    const Mesh input = io::read_mesh(options->input, read_options);
    atlas::AtlasOptions atlas_options;
    atlas_options.texel_size = options->texel_size;
    atlas_options.gutter = options->gutter;
    atlas_options.segment.max_cone_deg = options->max_cone;
    atlas_options.segment.max_crease_deg = options->max_crease;
    atlas_options.progress = &progress;
    const auto start = std::chrono::steady_clock::now();
    const atlas::Atlas result = atlas::compute_atlas(input, atlas_options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    Mesh mesh = input;
    atlas::apply_atlas(mesh, result);
    std::string baked;
    if (!options->no_bake) {
      atlas::BakeOptions bake;
      bake.dilate = std::max(1, options->gutter);
      // The input's own texture, when it had one, moves to the new atlas; otherwise the vertex colours.
      if (input.has_uvs() && input.has_textures()) {
        mesh.textures = {atlas::transfer_texture(input, mesh, result.width, result.height, bake)};
        baked = "the input's texture";
      } else if (input.has_colors()) {
        mesh.textures = {atlas::bake_vertex_colors(mesh, result.width, result.height, bake)};
        baked = "the vertex colours";
      }
    }
    io::WriteOptions write_options;
    write_options.progress = &progress;
    io::write_mesh(mesh, options->output, write_options);
    std::cout << std::fixed << std::setprecision(3) << "wrote " << options->output << ": " << mesh.vertex_count()
              << " vertices, " << mesh.face_count() << " faces, " << result.charts.size() << " charts in "
              << result.width << " x " << result.height << " texels (" << std::setprecision(1)
              << 100.0 * result.area_fraction << "% used), L2 stretch " << std::setprecision(3) << result.l2_stretch
              << " (worst triangle " << result.linf_stretch << "), " << seconds << " s\n";
    if (!baked.empty()) {
      // OBJ and PLY put the image beside the mesh (io/texture_files.h names it); GLB embeds it.
      const bool embedded = io::format_from_extension(options->output) == io::MeshFormat::glb;
      std::cout << "baked " << baked << " into the " << result.width << " x " << result.height << " texture"
                << (embedded ? " (embedded)" : " " + io::texture_io::texture_file_name(options->output, 0, 1)) << "\n";
    }
  });
}

}  // namespace scanpaint::cli
