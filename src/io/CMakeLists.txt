# Images are decoded through stb_image (libstb-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET GLOBAL stb)

scanpaint_add_library(io
  SOURCES
    byte_sink.cpp
    glb.cpp
    image_file.cpp
    mapped_file.cpp
    mesh_io.cpp
    obj.cpp
    off.cpp
    ply.cpp
    stl.cpp
    volume_file.cpp
  DEPS scanpaint::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json TBB::tbb PkgConfig::STB)
