#include <cmath>
#include <iostream>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "volume/mesh_from_volume.h"
#include "volume/smoothing.h"
#include "volume/volume_io.h"

namespace scanpaint::cli {

void add_mesh_from_volume_command(CLI::App& app) {
  struct Options {
    std::string input, output, series;
    float iso = 0;
    int smooth = 0;
    bool below = false, open = false, stats = false;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "mesh-from-volume",
      "Isosurface of a CT or MRI volume (NIfTI-1, NRRD, a DICOM folder) as a closed mesh in LPS millimetres");
  cmd->add_option("IN", options->input, "Volume: .nii, .nii.gz, .hdr, .nrrd, .nhdr, or a folder of DICOM slices")
      ->required();
  cmd->add_option("--iso", options->iso, "Iso value, in the file's units after rescaling (e.g. Hounsfield units)")
      ->required();
  cmd->add_option("-o,--output", options->output, "Output mesh (.ply .obj .off .glb ...)")->required();
  cmd->add_option("--smooth", options->smooth, "Taubin smoothing iterations, keeping the enclosed volume")
      ->check(CLI::Range(0, 1000));
  cmd->add_flag("--inside-below", options->below, "Inside is below the iso value (cavities, air) instead of above");
  cmd->add_flag("--open", options->open, "Leave the surface open where it meets the volume's border (default: capped)");
  cmd->add_option("--series", options->series, "DICOM: the SeriesInstanceUID to read when the folder holds several");
  cmd->add_flag("--stats", options->stats, "Print topology (closed, genus, components), area and enclosed volume");
  cmd->callback([options] {
    const io::MeshFormat out_format = io::format_from_extension(options->output);  // refuse a bad extension first
    (void)out_format;
    if (!std::isfinite(options->iso)) throw InvalidInput("--iso must be a finite number");
    TerminalProgress progress;
    volume::DicomOptions dicom;
    dicom.series_uid = options->series;
    dicom.progress = &progress;
    const volume::ScalarVolume v = volume::read_volume(options->input, dicom);
    const volume::ValueRange range = volume::value_range(v);
    volume::MeshFromVolumeOptions mesh_options;
    mesh_options.iso = options->iso;
    mesh_options.smooth_iterations = options->smooth;
    mesh_options.close_at_boundary = !options->open;
    mesh_options.inside_above = !options->below;
    mesh_options.progress = &progress;
    const Mesh mesh = volume::mesh_from_volume(v, mesh_options);
    io::WriteOptions write_options;
    write_options.progress = &progress;
    io::write_mesh(mesh, options->output, write_options);
    const Eigen::Vector3d spacing = v.spacing();
    std::cout << "read " << options->input << ": " << v.nx << " x " << v.ny << " x " << v.nz << " voxels of "
              << spacing.x() << " x " << spacing.y() << " x " << spacing.z() << " mm, values " << range.min << " to "
              << range.max << "\n";
    std::cout << "wrote " << options->output << ": " << mesh.vertex_count() << " vertices, " << mesh.face_count()
              << " triangles\n";
    if (options->stats) {
      const volume::SurfaceSummary s = volume::summarize_surface(mesh);
      std::cout << "closed: " << (s.closed ? "yes" : "no") << ", boundary edges: " << s.boundary_edges
                << ", non-manifold edges: " << s.nonmanifold_edges << ", components: " << s.components
                << ", euler characteristic: " << s.euler_characteristic;
      if (s.genus >= 0) std::cout << ", genus: " << s.genus;
      std::cout << "\narea: " << s.area_mm2 << " mm^2, enclosed volume: " << s.volume_mm3 << " mm^3\n";
    }
  });
}

}  // namespace scanpaint::cli
