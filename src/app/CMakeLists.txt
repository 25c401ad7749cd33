# The painter in two targets. app_logic: everything that needs no window (the document, the brush, the
# tools, the stylus, the command queue, the frame drawing through render::Renderer, the registration
# wizard, the tracker session, the demo and input scripts); the tests run it on the null renderer, and it
# links neither GLFW nor Dear ImGui. app: the GLFW window and the Dear ImGui panels over it. With render/,
# the only code that touches OpenGL.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GLFW3 REQUIRED IMPORTED_TARGET glfw3)
# Debian's libimgui-dev ships libimgui.a with the GLFW and OpenGL 3 backends compiled in (headers under
# imgui/backends); the OpenGL 3 backend loads GL by itself (dlopen), next to libepoxy.
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET GLOBAL imgui)

scanpaint_add_library(app_logic
  SOURCES
    brush_controller.cpp
    brush_presets.cpp
    brush_settings.cpp
    demo.cpp
    document.cpp
    input_script.cpp
    painter.cpp
    projector_output.cpp
    registration_wizard.cpp
    stylus_input.cpp
    tool_controller.cpp
    tracker_session.cpp
  # io is public: brush_settings.h names io's image and volume texture files.
  DEPS scanpaint::render scanpaint::paint scanpaint::registration scanpaint::tracking scanpaint::spatial scanpaint::session
       scanpaint::curves
       scanpaint::io)
# Its headers are app/... like the window's: both targets are the module app (the folder src/app).
set_target_properties(scanpaint_app_logic PROPERTIES SCANPAINT_MODULE app)

scanpaint_add_library(app
  SOURCES
    gui.cpp
    projector_window.cpp
    volume_dialog.cpp
    window.cpp
  DEPS scanpaint::app_logic scanpaint::volume
  PRIVATE_DEPS scanpaint::io PkgConfig::GLFW3 PkgConfig::IMGUI ${CMAKE_DL_LIBS})
