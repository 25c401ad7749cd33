scanpaint_add_test(render
  SOURCES
    camera_test.cpp
    gl_renderer_test.cpp
    image_test.cpp
    lazy_redraw_test.cpp
    mesh_sync_test.cpp
    null_renderer_test.cpp
    overlay_shapes_test.cpp
    render_cli_test.cpp
    textured_render_test.cpp
  DEPS scanpaint::render scanpaint::io)
if(TARGET scanpaint)
  add_dependencies(test_render scanpaint)
endif()
if(TARGET scanpaint_projector)
  target_sources(test_render PRIVATE projector_renderer_test.cpp projector_view_test.cpp)
endif()
