set(curves_test_sources
  curve_tool_test.cpp
  network_test.cpp
  rethread_test.cpp
  surface_fit_test.cpp
  trace_test.cpp)
# The trace command's test runs the scanpaint executable when it is part of the build.
if(TARGET scanpaint)
  list(APPEND curves_test_sources trace_cli_test.cpp)
endif()
scanpaint_add_test(curves
  SOURCES ${curves_test_sources}
  DEPS scanpaint::curves scanpaint::io nlohmann_json::nlohmann_json)
if(TARGET scanpaint)
  add_dependencies(test_curves scanpaint)
endif()
