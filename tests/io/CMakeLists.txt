scanpaint_add_test(io
  SOURCES
    glb_test.cpp
    image_file_test.cpp
    mesh_io_test.cpp
    obj_test.cpp
    off_test.cpp
    ply_test.cpp
    print_formats_test.cpp
    stl_test.cpp
    texture_interop_test.cpp
    texture_io_test.cpp
    volume_file_test.cpp
  DEPS scanpaint::io)
# Open3D (python3-open3d) reads back the textured files (tests skip when python3 cannot import it).
target_compile_definitions(test_io PRIVATE SCANPAINT_OPEN3D_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/open3d_read_textured.py")
# A second glTF implementation, to check that our GLB output is readable and that we read its output.
find_package(TinyGLTF REQUIRED)
target_link_libraries(test_io PRIVATE TinyGLTF::TinyGLTF)
# stb_image_write makes the test images (the code under test only decodes).
target_link_libraries(test_io PRIVATE PkgConfig::STB)
# lib3mf (the 3MF consortium's library, lib3mf-dev) reads back the 3MF files we write. Found by hand: its
# lib3MF.pc names -lzip, whose development link Debian's lib3mf-dev does not bring (lib3MF.so links it itself).
find_library(LIB3MF_LIBRARY 3MF REQUIRED)
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf REQUIRED)
target_link_libraries(test_io PRIVATE ${LIB3MF_LIBRARY})
target_include_directories(test_io SYSTEM PRIVATE ${LIB3MF_INCLUDE_DIR})
