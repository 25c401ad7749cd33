#pragma once
// One function per subcommand: each adds its CLI11 subcommand to the app and sets its callback. The
// callbacks throw scanpaint's exceptions; main() turns them into a message on stderr and exit status 1.

#include <CLI/CLI.hpp>

namespace scanpaint::cli {

void add_info_command(CLI::App& app);
void add_convert_command(CLI::App& app);
#ifdef SCANPAINT_HAVE_VOLUME
//! `mesh-from-volume IN --iso V -o OUT`: the isosurface of a CT or MRI volume.
void add_mesh_from_volume_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_ATLAS
//! `atlas IN OUT --texel-size S`: an automatic UV atlas and the colour baked into its texture.
void add_atlas_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_RENDER
void add_render_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_APP
void add_paint_command(CLI::App& app);
void add_demo_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_REGISTRATION
void add_register_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_TRACKING
void add_emulate_command(CLI::App& app);
//! `emulate vrpn`, added to the `emulate` subcommand by add_emulate_command.
void add_emulate_vrpn_command(CLI::App& emulate);
//! `emulate dtrack`, added to the `emulate` subcommand by add_emulate_command.
void add_emulate_dtrack_command(CLI::App& emulate);
//! `emulate openxr-runtime`: the test OpenXR runtime's manifest and motion (when the OpenXR loader is built in).
void add_emulate_openxr_command(CLI::App& emulate);
void add_calibrate_tip_command(CLI::App& app);
//! `record --source SPEC -o POSES.csv`: any pose source into a pose log.
void add_record_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_PROJECTOR
//! `calibrate-projector --touches TOUCHES.csv --width W --height H -o PROJECTOR.json`.
void add_calibrate_projector_command(CLI::App& app);
#ifdef SCANPAINT_HAVE_TRACKING
//! `emulate projector-touches`: a virtual projector's touches, added to the `emulate` subcommand.
void add_emulate_projector_command(CLI::App& emulate);
#endif
#endif
#if defined(SCANPAINT_HAVE_PROJECTOR) && defined(SCANPAINT_HAVE_RENDER) && defined(SCANPAINT_HAVE_REGISTRATION)
//! `projector-view MESH --projector PROJECTOR.json [--registration REG.json] -o OUT.png`.
void add_projector_view_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_PAINT
void add_replay_command(CLI::App& app);
#endif
#ifdef SCANPAINT_HAVE_CURVES
//! `trace MESH --poses POSES.csv -o CURVES.json`: strokes to a curve network, patches and B-spline surfaces.
void add_trace_command(CLI::App& app);
#endif

}  // namespace scanpaint::cli
