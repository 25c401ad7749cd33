# The only library besides app/ that touches OpenGL. GL comes through libepoxy; headless contexts through
# EGL (Mesa); PNG through stb.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET GLOBAL epoxy)
# io/ found stb already (it decodes images); render encodes PNG with it.
if(NOT TARGET PkgConfig::STB)
  pkg_check_modules(STB REQUIRED IMPORTED_TARGET GLOBAL stb)
endif()

scanpaint_add_library(render
  SOURCES
    camera.cpp
    gl_renderer.cpp
    gpu_layout.cpp
    headless_context.cpp
    image.cpp
    lazy_redraw.cpp
    mesh_sync.cpp
    null_renderer.cpp
    overlay_shapes.cpp
    snapshot.cpp
  DEPS scanpaint::core
  PRIVATE_DEPS scanpaint::io PkgConfig::EPOXY PkgConfig::STB)
# The projector view (a calibrated projector's image of the painted mesh), when the projector module is built.
if(TARGET scanpaint_projector)
  target_sources(scanpaint_render PRIVATE projector_renderer.cpp projector_view.cpp)
  target_link_libraries(scanpaint_render PUBLIC scanpaint::projector)
endif()
