scanpaint_add_library(tracking
  SOURCES
    dtrack_emulator.cpp
    dtrack_protocol.cpp
    dtrack_source.cpp
    fastrak_protocol.cpp
    fastrak_source.cpp
    object_reference.cpp
    one_euro_filter.cpp
    opentrack_source.cpp
    pivot_calibration.cpp
    pose_log.cpp
    pose_prediction.cpp
    pose_queue.cpp
    pose_source.cpp
    replay_source.cpp
    sample_age.cpp
    serial_port.cpp
    source_spec.cpp
    virtual_fastrak.cpp
    virtual_world.cpp
    vrpn_emulator.cpp
    vrpn_protocol.cpp
    vrpn_source.cpp
  DEPS scanpaint::core scanpaint::io Threads::Threads)

# OpenXR (the Khronos loader, libopenxr-dev): the pose source, the motion files of the test runtime, and the
# test runtime itself, a shared library the loader loads through a manifest (openxr_test_runtime/).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(OPENXR QUIET IMPORTED_TARGET openxr)
endif()
if(TARGET PkgConfig::OPENXR)
  target_sources(scanpaint_tracking PRIVATE openxr_motion.cpp openxr_source.cpp)
  target_link_libraries(scanpaint_tracking PRIVATE PkgConfig::OPENXR nlohmann_json::nlohmann_json)
  target_compile_definitions(scanpaint_tracking PUBLIC SCANPAINT_HAVE_OPENXR)
  add_subdirectory(openxr_test_runtime)
else()
  message(STATUS "OpenXR loader (pkg-config openxr) not found: the OpenXR pose source is left out")
endif()
