scanpaint_add_test(session
  SOURCES
    crc32_test.cpp
    curve_session_test.cpp
    fuzz_checksums_test.cpp
    journal_history_test.cpp
    journal_resize_test.cpp
    journal_test.cpp
    memory_budget_test.cpp
    paint_soak_test.cpp
    project_test.cpp
    session_test.cpp
    textured_session_test.cpp
  DEPS scanpaint::session scanpaint::io
  OPTIMIZED)  # the paint soak's harness (fuzz/paint_soak.h) does its work in this runner's own code
target_include_directories(test_session PRIVATE ${PROJECT_SOURCE_DIR})  # fuzz/checksums.h, fuzz/session_mesh.h

# The painting process the kill test SIGKILLs.
add_executable(session_kill_driver kill_driver.cpp)
target_link_libraries(session_kill_driver PRIVATE scanpaint::session scanpaint_test_support)
scanpaint_target_defaults(session_kill_driver)
add_executable(test_session_kill kill_test.cpp replay_project_test.cpp)
target_link_libraries(test_session_kill PRIVATE scanpaint::session scanpaint::io scanpaint_test_support GTest::gtest
                                                GTest::gtest_main)
target_compile_definitions(test_session_kill PRIVATE SCANPAINT_KILL_DRIVER_PATH="$<TARGET_FILE:session_kill_driver>")
add_dependencies(test_session_kill session_kill_driver)
if(TARGET scanpaint)
  add_dependencies(test_session_kill scanpaint)  # it kills `scanpaint replay --project` too
endif()
scanpaint_target_defaults(test_session_kill)
gtest_discover_tests(test_session_kill DISCOVERY_TIMEOUT 60 PROPERTIES LABELS session)

# Every seed and every kept crash of the fuzz targets, replayed through its parser without libFuzzer.
include(${PROJECT_SOURCE_DIR}/fuzz/fuzz_targets.cmake)
scanpaint_available_fuzz_targets(fuzz_targets)
foreach(name IN LISTS fuzz_targets)
  scanpaint_fuzz_target_libraries(${name} libs)
  scanpaint_fuzz_target_sources(${name} extra)
  add_executable(fuzz_replay_${name} ${PROJECT_SOURCE_DIR}/fuzz/targets/${name}.cpp ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp ${extra})
  target_link_libraries(fuzz_replay_${name} PRIVATE ${libs})
  target_include_directories(fuzz_replay_${name} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(fuzz_replay_${name} PRIVATE SCANPAINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # tests/support
  scanpaint_target_defaults(fuzz_replay_${name})
  add_test(NAME fuzz_replay.${name}
           COMMAND fuzz_replay_${name} ${PROJECT_SOURCE_DIR}/fuzz/corpus/${name} ${PROJECT_SOURCE_DIR}/fuzz/regressions/${name})
  set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS "session;fuzz")
endforeach()
