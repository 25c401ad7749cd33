scanpaint_add_library(paint
  SOURCES
    brush_file.cpp
    brush_volume.cpp
    canvas.cpp
    canvas_geometry.cpp
    filter.cpp
    sweep.cpp
    undo.cpp
  DEPS scanpaint::core scanpaint::spatial
  PRIVATE_DEPS nlohmann_json::nlohmann_json TBB::tbb)
