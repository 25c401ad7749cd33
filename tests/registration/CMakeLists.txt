scanpaint_add_test(registration
  SOURCES
    coarse_alignment_test.cpp
    horn_test.cpp
    icp_test.cpp
    pairs_csv_test.cpp
    point_index_test.cpp
    register_robustness_test.cpp
    register_test.cpp
    registration_file_test.cpp
    sample_screening_test.cpp
    synthetic_case.cpp
  DEPS scanpaint::registration scanpaint::io nlohmann_json::nlohmann_json
  # The twenty-rotation shards and the other bunny alignments take 5-30 s each: run them in parallel.
  SPLIT_SUITES CoarseAlignment)
# cmd_register_test runs the built `scanpaint register`.
if(TARGET scanpaint)
  target_sources(test_registration PRIVATE cmd_register_test.cpp)
  add_dependencies(test_registration scanpaint)
endif()
