add_executable(scanpaint
  main.cpp
  progress_bar.cpp
  cmd_convert.cpp
  cmd_info.cpp)
target_link_libraries(scanpaint PRIVATE scanpaint::core scanpaint::io CLI11::CLI11 nlohmann_json::nlohmann_json)
scanpaint_target_defaults(scanpaint)
# Every command includes CLI11 (through commands.h) and most write JSON: parsing them was most of each compile.
scanpaint_precompile_headers(scanpaint EXTRA <CLI/CLI.hpp> <nlohmann/json.hpp>)

# The commands of each further module, present when that module is part of the build (SCANPAINT_MODULES).
# main.cpp registers them under SCANPAINT_HAVE_<MODULE>.
function(scanpaint_cli_commands module)
  if(TARGET scanpaint_${module})
    target_sources(scanpaint PRIVATE ${ARGN})
    target_link_libraries(scanpaint PRIVATE scanpaint::${module})
    string(TOUPPER ${module} upper)
    target_compile_definitions(scanpaint PRIVATE SCANPAINT_HAVE_${upper})
  endif()
endfunction()
scanpaint_cli_commands(volume cmd_mesh_from_volume.cpp)
scanpaint_cli_commands(atlas cmd_atlas.cpp)
scanpaint_cli_commands(registration cmd_register.cpp)
scanpaint_cli_commands(projector cmd_calibrate_projector.cpp)
# `projector-view` renders (render/projector_view.h) with a registration.
if(TARGET scanpaint_projector AND TARGET scanpaint_registration)
  scanpaint_cli_commands(render cmd_projector_view.cpp)
endif()
scanpaint_cli_commands(render cmd_render.cpp)
scanpaint_cli_commands(app cmd_paint.cpp cmd_demo.cpp)
# The virtual Fastrak writes its hidden truth as REG.json, so the tracking commands need registration too.
if(TARGET scanpaint_registration)
  scanpaint_cli_commands(tracking cmd_emulate.cpp cmd_emulate_dtrack.cpp cmd_emulate_vrpn.cpp cmd_calibrate_tip.cpp cmd_record.cpp)
  if(TARGET scanpaint_tracking)
    target_link_libraries(scanpaint PRIVATE scanpaint::registration)
  endif()
endif()
# `replay` joins the data flow tracker → registration → paint.
if(TARGET scanpaint_tracking AND TARGET scanpaint_registration)
  scanpaint_cli_commands(paint cmd_replay.cpp)
  if(TARGET scanpaint_paint)
    target_link_libraries(scanpaint PRIVATE scanpaint::tracking scanpaint::registration)
  endif()
  # `replay --project` paints through a session (journaled, recoverable).
  if(TARGET scanpaint_paint AND TARGET scanpaint_session)
    target_link_libraries(scanpaint PRIVATE scanpaint::session)
    target_compile_definitions(scanpaint PRIVATE SCANPAINT_HAVE_SESSION)
  endif()
endif()
# `trace` reads the same pose logs and registrations as `replay`, through the live path.
if(TARGET scanpaint_paint AND TARGET scanpaint_registration)
  scanpaint_cli_commands(curves cmd_trace.cpp)
  if(TARGET scanpaint_curves)
    target_link_libraries(scanpaint PRIVATE scanpaint::paint scanpaint::registration scanpaint::tracking)
  endif()
endif()
# `emulate openxr-runtime`, when the OpenXR loader was found (tracking/CMakeLists.txt): the manifest it writes
# names the test runtime built here.
if(TARGET scanpaint_openxr_test_runtime AND TARGET scanpaint_registration)
  target_sources(scanpaint PRIVATE cmd_emulate_openxr.cpp)
  target_compile_definitions(scanpaint PRIVATE
    SCANPAINT_OPENXR_TEST_RUNTIME_PATH="$<TARGET_FILE:scanpaint_openxr_test_runtime>")
  add_dependencies(scanpaint scanpaint_openxr_test_runtime)
endif()
