scanpaint_add_test(projector
  SOURCES
    calibration_test.cpp
    camera_model_test.cpp
    projector_colors_test.cpp
    projector_file_test.cpp
    touches_csv_test.cpp
  DEPS scanpaint::projector scanpaint::io nlohmann_json::nlohmann_json)
# projector_cli_test runs the built `scanpaint calibrate-projector` and `emulate projector-touches`.
if(TARGET scanpaint)
  target_sources(test_projector PRIVATE projector_cli_test.cpp)
  add_dependencies(test_projector scanpaint)
  # The projector-view test reads the image back.
  if(TARGET scanpaint_render)
    target_link_libraries(test_projector PRIVATE scanpaint::render)
    target_compile_definitions(test_projector PRIVATE SCANPAINT_TEST_HAS_RENDER)
  endif()
endif()
