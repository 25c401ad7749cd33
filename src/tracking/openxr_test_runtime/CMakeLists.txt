# The test OpenXR runtime: a module the Khronos loader dlopens (named by a runtime manifest), exporting only
# xrNegotiateLoaderRuntimeInterface. It plays a motion file (tracking/openxr_motion.h) and links no scanpaint
# library. Tests and `scanpaint emulate openxr-runtime` find it through SCANPAINT_OPENXR_TEST_RUNTIME_PATH.
add_library(scanpaint_openxr_test_runtime MODULE test_runtime.cpp)
target_link_libraries(scanpaint_openxr_test_runtime PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(scanpaint_openxr_test_runtime PRIVATE ${OPENXR_INCLUDE_DIRS})
set_target_properties(scanpaint_openxr_test_runtime PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON UNITY_BUILD OFF)
scanpaint_target_defaults(scanpaint_openxr_test_runtime)
set_target_properties(scanpaint_openxr_test_runtime PROPERTIES UNITY_BUILD OFF)
