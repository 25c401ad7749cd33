cmake_minimum_required(VERSION 3.25)
project(scanpaint VERSION 0.1.0 LANGUAGES CXX C)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SCANPAINT_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(SCANPAINT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SCANPAINT_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SCANPAINT_BUILD_APP "Build the OpenGL painter (render/ and app/)" ON)
# Building a subset (e.g. -DSCANPAINT_MODULES="core;io") is for working on one part at a time. The default,
# "all", is spelt out here rather than in the cache, so that an existing build tree picks up a new module.
set(SCANPAINT_ALL_MODULES core io volume spatial atlas registration tracking projector paint texel curves session render app cli)
set(SCANPAINT_MODULES all CACHE STRING "Modules to build, in dependency order, or all")
if(SCANPAINT_MODULES STREQUAL "all")
  set(SCANPAINT_MODULES ${SCANPAINT_ALL_MODULES})
endif()
if(NOT SCANPAINT_BUILD_APP)
  list(REMOVE_ITEM SCANPAINT_MODULES render app)
endif()
option(SCANPAINT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SCANPAINT_PCH "Precompile the common standard, Eigen and GoogleTest headers per target (faster builds)" ON)
# Unity builds: each target's sources compiled a few at a time as one translation unit, so that the headers
# and the inline and template code they share are parsed and compiled once per batch, not once per file
# (docs/benchmarks.md, build times). A full build is faster; rebuilding after a one-file change compiles its
# whole batch, so day-to-day trees may turn it off. The files of one target therefore must not define the
# same name in their anonymous namespaces.
option(SCANPAINT_UNITY "Compile each target's sources in unity batches (faster full builds)" ON)
set(SCANPAINT_UNITY_BATCH_SIZE 8 CACHE STRING "Source files per unity translation unit")
option(SCANPAINT_BUILD_FUZZERS "Build the libFuzzer targets under fuzz/ (needs clang; see docs/fuzzing.md)" OFF)
if(SCANPAINT_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SCANPAINT_BUILD_FUZZERS needs clang (CC=clang-14 CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Coverage instrumentation in every library, so that libFuzzer sees inside the parsers it drives.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ScanpaintTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

if(SCANPAINT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(SCANPAINT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(src)
if(SCANPAINT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SCANPAINT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SCANPAINT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
