scanpaint_add_library(io
  SOURCES
    byte_sink.cpp
    glb.cpp
    mapped_file.cpp
    mesh_io.cpp
    obj.cpp
    off.cpp
    ply.cpp
    stl.cpp
  DEPS scanpaint::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json TBB::tbb)
