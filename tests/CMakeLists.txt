add_library(scanpaint_test_support STATIC support/test_meshes.cpp support/temp_dir.cpp support/run.cpp
  support/virtual_display.cpp)
target_link_libraries(scanpaint_test_support PUBLIC scanpaint::core GTest::gtest)
target_include_directories(scanpaint_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
scanpaint_target_defaults(scanpaint_test_support)
target_compile_definitions(scanpaint_test_support PUBLIC SCANPAINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET scanpaint)
  # Tests that run the command line find it here; their runners must add_dependencies(<runner> scanpaint).
  target_compile_definitions(scanpaint_test_support PUBLIC SCANPAINT_CLI_PATH="$<TARGET_FILE:scanpaint>")
endif()

foreach(module ${SCANPAINT_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(include_rules)
