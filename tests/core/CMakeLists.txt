scanpaint_add_test(core
  SOURCES
    mesh_test.cpp
    remesh_test.cpp
    subdivide_test.cpp
    topology_test.cpp
    transform_test.cpp
    voxel_hash_test.cpp
  DEPS scanpaint::core)
