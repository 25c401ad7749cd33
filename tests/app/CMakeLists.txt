# The painter's window-free logic (scanpaint::app_logic) on the null renderer, without GLFW or Dear ImGui.
scanpaint_add_test(app_logic
  SOURCES
    brush_settings_test.cpp
    command_queue_test.cpp
    demo_test.cpp
    document_test.cpp
    input_script_test.cpp
    painter_curves_test.cpp
    painter_object_reference_test.cpp
    painter_project_test.cpp
    painter_test.cpp
    projector_output_test.cpp
    painter_texture_test.cpp
    registration_wizard_test.cpp
    tracker_session_test.cpp
  DEPS scanpaint::app_logic scanpaint::io nlohmann_json::nlohmann_json
  # The headless demo is long; the rest of its suite runs beside it.
  SPLIT_SUITES Demo)
# The panels (a window-less ImGui context) and the real window (the scanpaint program under Xvfb).
scanpaint_add_test(app
  SOURCES
    gui_test.cpp
    projector_window_test.cpp
    volume_dialog_test.cpp
    window_test.cpp
  DEPS scanpaint::app scanpaint::io PkgConfig::IMGUI
  # The window tests each start an Xvfb and a software-rendered painter: they run one at a time.
  RESOURCE_LOCK x_display LOCKED_SUITES PainterWindow)
if(TARGET scanpaint)
  add_dependencies(test_app scanpaint)
endif()
