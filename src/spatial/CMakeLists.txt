find_package(embree 3 REQUIRED)

scanpaint_add_library(spatial
  SOURCES
    surface_query.cpp
  DEPS scanpaint::core
  PRIVATE_DEPS embree TBB::tbb)
scanpaint_hot_code(scanpaint_spatial)
