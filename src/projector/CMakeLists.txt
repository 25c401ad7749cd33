# Projector calibration from stylus touches (camera model, DLT, Levenberg–Marquardt), PROJECTOR.json and
# TOUCHES.csv, and the virtual projector. No OpenGL: the projector view lives in render/.
scanpaint_add_library(projector
  SOURCES
    calibration.cpp
    camera_model.cpp
    projector_colors.cpp
    projector_file.cpp
    touches_csv.cpp
    virtual_projector.cpp
  DEPS scanpaint::core scanpaint::spatial
  PRIVATE_DEPS scanpaint::io nlohmann_json::nlohmann_json)
