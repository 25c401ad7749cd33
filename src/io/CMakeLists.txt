# Images are decoded through stb_image (libstb-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET GLOBAL stb)
# 3MF packages are ZIP archives deflated through zlib.
find_package(ZLIB REQUIRED)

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
    print_formats.cpp
    stl.cpp
    texture_files.cpp
    volume_file.cpp
    zip_writer.cpp
  DEPS scanpaint::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json TBB::tbb PkgConfig::STB ZLIB::ZLIB)
