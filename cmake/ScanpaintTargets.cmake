# Helpers that give every scanpaint target the same language level, warnings and sanitizer flags,
# set per target rather than through global CMAKE_CXX_FLAGS.

# The include rules: at the end of the top-level CMakeLists.txt, when every target and every link exists (some
# are added late, e.g. render's projector), each target's include path becomes its own tree of the modules it
# may include (cmake/ScanpaintIncludeRules.cmake).
include(${CMAKE_CURRENT_LIST_DIR}/ScanpaintIncludeRules.cmake)
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL scanpaint_enforce_include_rules)

# The standard, Eigen and (for tests) GoogleTest headers that most files include, precompiled once per target
# when SCANPAINT_PCH is on: parsing them was about half of every compile.
set(SCANPAINT_PCH_HEADERS
    <algorithm> <array> <chrono> <cmath> <cstdint> <cstring> <filesystem> <fstream> <functional> <limits>
    <memory> <optional> <random> <span> <sstream> <string> <string_view> <vector> <Eigen/Core> <Eigen/Geometry>)
set(SCANPAINT_TEST_PCH_HEADERS <gtest/gtest.h> <gmock/gmock.h>)

function(scanpaint_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  if(SCANPAINT_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${SCANPAINT_UNITY_BATCH_SIZE})
  endif()
  target_compile_options(${target} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual -Wimplicit-fallthrough>)
  if(SCANPAINT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(SCANPAINT_SANITIZE)
    # -O1 (after the build type's -O3, so it wins): ASan's recommended level, and it compiles less than half as
    # long as -O2 under ASan; scanpaint_hot_code() raises it where the tests need speed.
    # UBSan's vptr check (member calls through an object of the wrong dynamic type) is left out: with ASan it
    # doubled the compile time of the Eigen-heavy files (48.7 s -> 26.2 s for tracking/virtual_world.cpp).
    target_compile_options(${target} PRIVATE -O1 -fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined -fno-sanitize=vptr)
  endif()
endfunction()

# Code whose tests spend minutes in tight Eigen loops (registration, spatial queries): -O2 in the sanitized
# build too, where -O1 leaves Eigen's expression templates uninlined and the registration trials ran ~10 times
# slower than in Release (CoarseAlignment.TwentyRandomRotationsWithoutPairs: 33 s in Release, 372 s).
function(scanpaint_hot_code target)
  if(SCANPAINT_SANITIZE)
    target_compile_options(${target} PRIVATE -O2)
  endif()
endfunction()

# For targets with many sources (the libraries, the test runners, the command line); a one- or two-file
# target would spend more on its precompiled header than it saves. TEST adds the GoogleTest headers.
# EXTRA adds headers that most of the target's files include (the command line's CLI11 and JSON).
function(scanpaint_precompile_headers target)
  cmake_parse_arguments(ARG "TEST" "" "EXTRA" ${ARGN})
  # A unity batch already parses its headers once; a precompiled header would cost more than it saves.
  if(SCANPAINT_PCH AND NOT SCANPAINT_UNITY)
    set(headers ${SCANPAINT_PCH_HEADERS} ${ARG_EXTRA})
    if(ARG_TEST)
      list(APPEND headers ${SCANPAINT_TEST_PCH_HEADERS})
    endif()
    target_precompile_headers(${target} PRIVATE ${headers})
  endif()
endfunction()

# scanpaint_add_library(core SOURCES a.cpp b.cpp DEPS Eigen3::Eigen PRIVATE_DEPS TBB::tbb)
# creates scanpaint_core with the alias scanpaint::core.
function(scanpaint_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(scanpaint_${name} STATIC ${ARG_SOURCES})
  add_library(scanpaint::${name} ALIAS scanpaint_${name})
  # No include directory here: scanpaint_enforce_include_rules() gives each target its own tree of the modules
  # it may include (cmake/ScanpaintIncludeRules.cmake).
  # Its module is the folder under src/ it is defined in (two libraries of one folder share its headers).
  file(RELATIVE_PATH module_dir ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  string(REGEX MATCH "^[^/]+" module "${module_dir}")
  set_target_properties(scanpaint_${name} PROPERTIES SCANPAINT_MODULE ${module})
  target_link_libraries(scanpaint_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  scanpaint_target_defaults(scanpaint_${name})
  scanpaint_precompile_headers(scanpaint_${name})
endfunction()

# scanpaint_add_test(core SOURCES mesh_test.cpp DEPS scanpaint::core) creates the test runner
# test_core and registers its tests with ctest, one ctest test per GoogleTest suite
# (cmake/ScanpaintListTests.cmake says why). RESOURCE_LOCK name: ctest never runs two of these tests at once
# (for tests that share something, such as X servers started through xvfb-run); LOCKED_SUITES limits it to
# those suites. SPLIT_SUITES: suites whose tests are registered one by one, so that their long tests run in
# parallel. In the sanitized build a runner's own files are compiled -Og (a third less compile time than -O1;
# the code they test is in the libraries, compiled as those are); OPTIMIZED compiles them -O2 instead, for a
# runner whose own files do the heavy work (the paint soak's harness and invariant checks).
set(SCANPAINT_LIST_TESTS_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/ScanpaintListTests.cmake)
function(scanpaint_add_test name)
  cmake_parse_arguments(ARG "OPTIMIZED" "RESOURCE_LOCK" "SOURCES;DEPS;SPLIT_SUITES;LOCKED_SUITES" ${ARGN})
  add_executable(test_${name} ${ARG_SOURCES})
  target_link_libraries(test_${name} PRIVATE ${ARG_DEPS} scanpaint_test_support GTest::gtest GTest::gtest_main GTest::gmock)
  scanpaint_target_defaults(test_${name})
  if(SCANPAINT_SANITIZE AND NOT ARG_OPTIMIZED)
    target_compile_options(test_${name} PRIVATE -Og)  # after scanpaint_target_defaults' -O1, so it wins
  endif()
  if(SCANPAINT_SANITIZE AND ARG_OPTIMIZED)
    target_compile_options(test_${name} PRIVATE -O2)  # clang's -O1 left the soak's Eigen loops uninlined
  endif()
  scanpaint_precompile_headers(test_${name} TEST)
  set(ctest_file ${CMAKE_CURRENT_BINARY_DIR}/test_${name}_tests.cmake)
  string(REPLACE ";" "," split_suites "${ARG_SPLIT_SUITES}")
  string(REPLACE ";" "," locked_suites "${ARG_LOCKED_SUITES}")
  add_custom_command(TARGET test_${name} POST_BUILD BYPRODUCTS ${ctest_file}
    COMMAND ${CMAKE_COMMAND} -D TEST_EXECUTABLE=$<TARGET_FILE:test_${name}> -D CTEST_FILE=${ctest_file}
            -D LABEL=${name} -D RESOURCE_LOCK=${ARG_RESOURCE_LOCK} -D LOCKED_SUITES=${locked_suites}
            -D SPLIT_SUITES=${split_suites}
            -D WORKING_DIRECTORY=${CMAKE_CURRENT_BINARY_DIR} -P ${SCANPAINT_LIST_TESTS_SCRIPT}
    VERBATIM)
  set(include_file ${CMAKE_CURRENT_BINARY_DIR}/test_${name}_include.cmake)
  file(WRITE ${include_file}
       "if(EXISTS [==[${ctest_file}]==])\n  include([==[${ctest_file}]==])\nelse()\n"
       "  add_test(test_${name}_NOT_BUILT test_${name}_NOT_BUILT)\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${include_file})
endfunction()

function(scanpaint_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(bench_${name} ${ARG_SOURCES})
  target_link_libraries(bench_${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  scanpaint_target_defaults(bench_${name})
endfunction()
