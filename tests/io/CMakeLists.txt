scanpaint_add_test(io
  SOURCES
    glb_test.cpp
    mesh_io_test.cpp
    obj_test.cpp
    off_test.cpp
    ply_test.cpp
    stl_test.cpp
  DEPS scanpaint::io)
