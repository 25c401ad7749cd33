#include <iostream>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/errors.h"
#include "core/subdivide.h"
#include "io/mesh_io.h"

namespace scanpaint::cli {

void add_convert_command(CLI::App& app) {
  struct Options {
    std::string input, output;
    int subdivide = 0;
    bool ascii = false;
    bool weld = false;
    bool triangle_colors = false;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a mesh between formats (chosen by extension)");
  cmd->add_option("IN", options->input, "Input mesh (.ply .obj .off .stl .glb)")->required();
  cmd->add_option("OUT", options->output,
                  "Output mesh (.ply .obj .off .glb; for printing: .3mf and .wrl with colour, .stl without)")
      ->required();
  cmd->add_option("--subdivide", options->subdivide, "Levels of 1->4 midpoint subdivision")
      ->check(CLI::Range(0, 8));
  cmd->add_flag("--ascii", options->ascii, "Write PLY as ASCII instead of binary little-endian");
  cmd->add_flag("--weld", options->weld,
                "Merge vertices at exactly the same position, in order of first occurrence (renumbers vertices; "
                "for GLB that splits every corner, as Blender writes)");
  cmd->add_flag("--triangle-colors", options->triangle_colors,
                "3MF: one colour per triangle (the mean of its corners) instead of one per vertex");
  cmd->callback([options] {
    // Refuse an unknown output format before doing any work.
    const io::MeshFormat out_format = io::format_from_extension(options->output);
    if (options->triangle_colors && out_format != io::MeshFormat::threemf)
      throw InvalidInput("--triangle-colors applies to .3mf output only");
    TerminalProgress progress;
    io::ReadOptions read_options;
    read_options.progress = &progress;
    read_options.weld = options->weld;
    Mesh mesh = io::read_mesh(options->input, read_options);
    if (options->subdivide > 0) {
      Mesh subdivided = subdivide_midpoint(mesh, options->subdivide, &progress);
      // Subdivision keeps the original vertices first, so their shift and exact coordinates still apply.
      subdivided.global_shift = mesh.global_shift;
      subdivided.source_positions = std::move(mesh.source_positions);
      mesh = std::move(subdivided);
    }
    io::WriteOptions write_options;
    write_options.ascii = options->ascii;
    write_options.progress = &progress;
    write_options.print_triangle_colors = options->triangle_colors;
    io::write_mesh(mesh, options->output, write_options);
    std::cout << "wrote " << options->output << ": " << mesh.vertex_count() << " vertices, " << mesh.face_count()
              << " faces\n";
    // Say what a print format leaves out, so that nobody takes it for a copy of the mesh.
    if (out_format == io::MeshFormat::stl) {
      std::cout << "note: STL keeps the geometry only (no colour, no coefficients, every corner its own vertex)\n";
    } else if (out_format == io::MeshFormat::threemf || out_format == io::MeshFormat::vrml) {
      if (!mesh.has_colors()) std::cout << "note: the mesh has no colours; the print will be uncoloured\n";
      std::cout << "note: " << to_string(out_format)
                << " is written for printing only (scanpaint does not read it back; the coefficients are not kept)\n";
    }
  });
}

}  // namespace scanpaint::cli
