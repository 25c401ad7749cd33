set(paint_test_sources
  brush_file_test.cpp
  brush_volume_test.cpp
  canvas_test.cpp
  color_source_test.cpp
  displace_test.cpp
  filter_test.cpp
  refine_test.cpp
  image_texture_test.cpp
  live_path_test.cpp
  pressure_test.cpp
  solid_texture_test.cpp
  sweep_test.cpp
  undo_test.cpp)
# The replay command's test runs the scanpaint executable when it is part of the build.
if(TARGET scanpaint)
  list(APPEND paint_test_sources replay_cli_test.cpp replay_object_station_test.cpp)
endif()
scanpaint_add_test(paint
  SOURCES ${paint_test_sources}
  DEPS scanpaint::paint scanpaint::io TBB::tbb PkgConfig::STB)
if(TARGET scanpaint)
  add_dependencies(test_paint scanpaint)
endif()
