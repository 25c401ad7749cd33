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
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a mesh between formats (chosen by extension)");
  cmd->add_option("IN", options->input, "Input mesh (.ply .obj .off .stl .glb)")->required();
  cmd->add_option("OUT", options->output, "Output mesh (.ply .obj .off .glb)")->required();
  cmd->add_option("--subdivide", options->subdivide, "Levels of 1->4 midpoint subdivision")
      ->check(CLI::Range(0, 8));
  cmd->add_flag("--ascii", options->ascii, "Write PLY as ASCII instead of binary little-endian");
  cmd->add_flag("--weld", options->weld,
                "Merge vertices at exactly the same position, in order of first occurrence (renumbers vertices; "
                "for GLB that splits every corner, as Blender writes)");
  cmd->callback([options] {
    // Refuse an unsupported output before doing any work.
    const MeshFormat out_format = format_from_extension(options->output);
    if (out_format == MeshFormat::stl)
      throw IoError(options->output, "writing STL is not supported (it cannot keep vertex order or colours)");
    TerminalProgress progress;
    ReadOptions read_options;
    read_options.progress = &progress;
    read_options.weld = options->weld;
    Mesh mesh = read_mesh(options->input, read_options);
    if (options->subdivide > 0) {
      Mesh subdivided = subdivide_midpoint(mesh, options->subdivide, &progress);
      // Subdivision keeps the original vertices first, so their shift and exact coordinates still apply.
      subdivided.global_shift = mesh.global_shift;
      subdivided.source_positions = std::move(mesh.source_positions);
      mesh = std::move(subdivided);
    }
    WriteOptions write_options;
    write_options.ascii = options->ascii;
    write_options.progress = &progress;
    write_mesh(mesh, options->output, write_options);
    std::cout << "wrote " << options->output << ": " << mesh.vertex_count() << " vertices, " << mesh.face_count()
              << " faces\n";
  });
}

}  // namespace scanpaint::cli
