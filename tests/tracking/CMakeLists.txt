scanpaint_add_test(tracking
  SOURCES
    dtrack_test.cpp
    fastrak_protocol_test.cpp
    fastrak_source_test.cpp
    object_move_test.cpp
    object_reference_test.cpp
    openxr_test.cpp
    one_euro_filter_test.cpp
    pivot_calibration_test.cpp
    pivot_end_to_end_test.cpp
    pose_log_test.cpp
    pose_prediction_test.cpp
    pose_queue_test.cpp
    replay_opentrack_test.cpp
    source_spec_test.cpp
    surface_sampling_test.cpp
    virtual_fastrak_test.cpp
    vrpn_test.cpp
    tracking_cli_test.cpp
  DEPS scanpaint::tracking scanpaint::paint scanpaint::io nlohmann_json::nlohmann_json)
if(TARGET scanpaint)
  add_dependencies(test_tracking scanpaint)
endif()
# The OpenXR tests load the test runtime through the Khronos loader (the manifest names this file).
if(TARGET scanpaint_openxr_test_runtime)
  add_dependencies(test_tracking scanpaint_openxr_test_runtime)
  target_compile_definitions(test_tracking PRIVATE
    SCANPAINT_OPENXR_TEST_RUNTIME_PATH="$<TARGET_FILE:scanpaint_openxr_test_runtime>")
endif()
