scanpaint_add_library(atlas
  SOURCES
    atlas.cpp
    bake.cpp
    charts.cpp
    flatten.cpp
    pack.cpp
    texel_raster.cpp
  DEPS scanpaint::core
  PRIVATE_DEPS TBB::tbb)
scanpaint_hot_code(scanpaint_atlas)
