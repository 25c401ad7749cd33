#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/option_checks.h"
#include "cli/progress_bar.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "render/image.h"
#include "render/snapshot.h"

namespace scanpaint::cli {

namespace {
// out.png, frame 3 → out_003.png.
std::filesystem::path numbered(const std::filesystem::path& path, int index) {
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "_%03d", index);
  std::filesystem::path name = path.stem();
  name += suffix;
  name += path.extension();
  return path.parent_path() / name;
}
}  // namespace

void add_render_command(CLI::App& app) {
  struct Options {
    std::string mesh, output, up = "y";
    render::SnapshotOptions snapshot;
    int turntable = 0;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("render", "Render a mesh to PNG with no display (headless OpenGL)");
  cmd->add_option("MESH", options->mesh, "Mesh file (.ply .obj .off .stl .glb)")->required();
  cmd->add_option("-o,--output", options->output, "Output PNG (with --turntable: OUT_000.png, ...)")->required();
  cmd->add_option("--width", options->snapshot.width, "Image width in pixels")->check(CLI::Range(1, 16384));
  cmd->add_option("--height", options->snapshot.height, "Image height in pixels")->check(CLI::Range(1, 16384));
  // Every float option is checked finite first: CLI::Range and CLI::PositiveNumber let NaN through.
  cmd->add_option("--up", options->up, "The mesh axis drawn up: x, y, z, -x, -y or -z (glTF: y; many scanners: z)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            return render::parse_up_axis(text) ? "" : "'" + text + "' is not an axis: x, y, z, -x, -y or -z";
          },
          "AXIS", "axis"));
  cmd->add_option("--azimuth", options->snapshot.azimuth_deg,
                  "Camera azimuth in degrees about the up axis (0: the front, +Z with Y up, -Y with Z up)")
      ->check(finite_number<float>());
  cmd->add_option("--elevation", options->snapshot.elevation_deg, "Camera elevation in degrees")
      ->check(finite_number<float>())
      ->check(CLI::Range(-89.0, 89.0));
  cmd->add_option("--scale", options->snapshot.display_scale, "Display scale of the mesh")
      ->check(finite_number<float>())
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--wireframe", options->snapshot.wireframe, "Draw the triangle edges");
  cmd->add_option("--turntable", options->turntable, "Render N images around the mesh")->check(CLI::Range(1, 3600));
  cmd->callback([options] {
    options->snapshot.up = *render::parse_up_axis(options->up);  // checked by the option's validator
    const std::filesystem::path output = options->output;
    if (output.extension() != ".png" && output.extension() != ".PNG")
      throw InvalidInput("output " + output.string() + " must end in .png");
    TerminalProgress progress;
    io::ReadOptions read_options;
    read_options.progress = &progress;
    Mesh mesh = io::read_mesh(options->mesh, read_options);
    if (!mesh.has_normals()) compute_vertex_normals(mesh);
    render::HeadlessContext context;
    render::GlRenderer renderer({.offscreen = true});
    if (options->turntable > 0) {
      const auto images = render::render_turntable(renderer, mesh, options->snapshot, options->turntable);
      for (std::size_t i = 0; i < images.size(); ++i) {
        const auto path = numbered(output, static_cast<int>(i));
        render::write_png(images[i], path);
        std::cout << "wrote " << path.string() << "\n";
      }
    } else {
      render::write_png(render::render_snapshot(renderer, mesh, options->snapshot), output);
      std::cout << "wrote " << output.string() << " (" << options->snapshot.width << "x" << options->snapshot.height
                << ", " << renderer.description() << ")\n";
    }
  });
}

}  // namespace scanpaint::cli
