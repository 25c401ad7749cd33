# libFuzzer targets (clang only; configured with -DSCANPAINT_BUILD_FUZZERS=ON, see docs/fuzzing.md).
# fuzz_<name> runs targets/<name>.cpp under libFuzzer with the sanitizers of SCANPAINT_SANITIZE;
# fuzz_make_seeds writes corpus/ from meshes, records and files made by scanpaint's own writers.
include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz_targets.cmake)
scanpaint_available_fuzz_targets(available)

foreach(name IN LISTS available)
  scanpaint_fuzz_target_libraries(${name} libs)
  scanpaint_fuzz_target_sources(${name} extra)
  add_executable(fuzz_${name} targets/${name}.cpp ${extra})
  target_link_libraries(fuzz_${name} PRIVATE ${libs})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(fuzz_${name} PRIVATE SCANPAINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # tests/support
  scanpaint_target_defaults(fuzz_${name})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_make_seeds PRIVATE scanpaint::core scanpaint::io)
foreach(module tracking registration paint session)
  if(TARGET scanpaint_${module})
    string(TOUPPER ${module} upper)
    target_link_libraries(fuzz_make_seeds PRIVATE scanpaint::${module})
    target_compile_definitions(fuzz_make_seeds PRIVATE SCANPAINT_HAVE_${upper})
  endif()
endforeach()
scanpaint_target_defaults(fuzz_make_seeds)
