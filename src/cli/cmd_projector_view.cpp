// `scanpaint projector-view`: the painted mesh as a calibrated projector sees it, written as a PNG of the
// projector's size (what a second display would show).
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "projector/projector_file.h"
#include "registration/registration_file.h"
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "render/image.h"
#include "render/projector_view.h"

namespace scanpaint::cli {

void add_projector_view_command(CLI::App& app) {
  struct Options {
    std::string mesh, projector, registration, output;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "projector-view",
      "Render the mesh as a calibrated projector sees it (its intrinsics, distortion and pose; black where the object "
      "is not), with no display (EGL)");
  cmd->add_option("mesh", o->mesh, "The painted mesh")->required();
  cmd->add_option("--projector", o->projector, "PROJECTOR.json (from calibrate-projector)")->required();
  cmd->add_option("--registration", o->registration,
                  "REG.json mapping tracker space to the mesh (default: the mesh is in tracker coordinates)");
  cmd->add_option("-o,--output", o->output, "PNG to write, the projector's size")->required();
  cmd->callback([o] {
    const projector::ProjectorRecord projector = projector::read_projector(o->projector);
    const Similarity mesh_from_tracker =
        o->registration.empty() ? Similarity{} : registration::read_registration(o->registration).mesh_from_tracker;
    const Mesh mesh = io::read_mesh(o->mesh);
    const render::ProjectorView view(projector.model);
    render::HeadlessContext context;
    render::GlRenderer renderer({.offscreen = true});
    render::write_png(view.render(renderer, mesh, mesh_from_tracker), o->output);
  });
}

}  // namespace scanpaint::cli
