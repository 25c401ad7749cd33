scanpaint_add_test(texel
  SOURCES texel_canvas_test.cpp texel_map_test.cpp texel_test_meshes.cpp
  DEPS scanpaint::texel scanpaint::io TBB::tbb)
