scanpaint_add_library(curves
  SOURCES
    curve_tool.cpp
    edge_path.cpp
    trace.cpp
    network.cpp
    network_file.cpp
    rethread.cpp
    patches.cpp
    surface_fit.cpp
    freeform_obj.cpp
  DEPS scanpaint::core scanpaint::spatial scanpaint::paint
  PRIVATE_DEPS scanpaint::io nlohmann_json::nlohmann_json)
