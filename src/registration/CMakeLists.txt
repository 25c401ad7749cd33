scanpaint_add_library(registration
  SOURCES
    coarse_alignment.cpp
    horn.cpp
    icp.cpp
    pairs_csv.cpp
    point_index.cpp
    quality.cpp
    register.cpp
    registration_file.cpp
    sample_screening.cpp
  DEPS scanpaint::core scanpaint::spatial
  PRIVATE_DEPS scanpaint::io nlohmann_json::nlohmann_json TBB::tbb)
scanpaint_hot_code(scanpaint_registration)
