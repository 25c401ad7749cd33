scanpaint_add_library(texel
  SOURCES
    texel_canvas.cpp
    texel_map.cpp
  DEPS scanpaint::core scanpaint::spatial scanpaint::paint
  PRIVATE_DEPS TBB::tbb)
scanpaint_hot_code(scanpaint_texel)
