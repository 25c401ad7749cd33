scanpaint_add_library(core
  SOURCES
    errors.cpp
    memory.cpp
    editable_topology.cpp
    mesh.cpp
    sampling.cpp
    subdivide.cpp
    topology.cpp
    transform.cpp
    units.cpp
    voxel_hash.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS TBB::tbb)
