scanpaint_add_library(core
  SOURCES
    editable_topology.cpp
    errors.cpp
    memory.cpp
    memory_budget.cpp
    mesh.cpp
    remesh.cpp
    sampling.cpp
    subdivide.cpp
    topology.cpp
    transform.cpp
    units.cpp
    voxel_hash.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS TBB::tbb)
