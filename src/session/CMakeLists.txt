scanpaint_add_library(session
  SOURCES
    crc32.cpp
    curve_history.cpp
    hash.cpp
    journal.cpp
    mesh_codec.cpp
    project.cpp
    session.cpp
  DEPS scanpaint::core scanpaint::io scanpaint::paint scanpaint::registration scanpaint::tracking
  PRIVATE_DEPS nlohmann_json::nlohmann_json Threads::Threads)
