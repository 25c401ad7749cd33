scanpaint_add_library(paint
  SOURCES
    brush_file.cpp
    brush_volume.cpp
    canvas.cpp
    canvas_geometry.cpp
    filter.cpp
    image_texture.cpp
    live_path.cpp
    solid_texture.cpp
    sweep.cpp
    undo.cpp
  DEPS scanpaint::core scanpaint::io scanpaint::spatial scanpaint::tracking
  PRIVATE_DEPS nlohmann_json::nlohmann_json TBB::tbb)
# -O2 in the sanitized build too: the paint soak (PaintSoakSeed.*) spends its time here, and clang's -O1 ran it
# a quarter slower for 4 s more compile time.
scanpaint_hot_code(scanpaint_paint)
