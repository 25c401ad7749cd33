scanpaint_add_test(io
  SOURCES
    glb_test.cpp
    image_file_test.cpp
    mesh_io_test.cpp
    obj_test.cpp
    off_test.cpp
    ply_test.cpp
    stl_test.cpp
    volume_file_test.cpp
  DEPS scanpaint::io)
# A second glTF implementation, to check that our GLB output is readable and that we read its output.
find_package(TinyGLTF REQUIRED)
target_link_libraries(test_io PRIVATE TinyGLTF::TinyGLTF)
# stb_image_write makes the test images (the code under test only decodes).
target_link_libraries(test_io PRIVATE PkgConfig::STB)
