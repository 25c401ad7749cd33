scanpaint_add_test(spatial
  SOURCES
    surface_query_test.cpp
    triangle_distance_test.cpp
  DEPS scanpaint::spatial scanpaint::io TBB::tbb)
