# Run after each test runner is linked (scanpaint_add_test): lists the runner's GoogleTest tests and writes
# the ctest file that registers them. Each test suite is one ctest test (`Suite`, run as
# --gtest_filter=Suite.*), so that ctest starts one sanitized process per suite rather than per test (the
# start-up and leak check of a sanitized runner cost about 0.2 s, more than most tests). Suites that are
# parameterized (a '/' in their name, such as Seeds/PaintSoakSeed) and the suites named in SPLIT_SUITES
# (comma-separated: long ones that should run in parallel) are registered test by test (`Suite.Test`).
#
# RESOURCE_LOCK goes to the suites named in LOCKED_SUITES (comma-separated), or to every test without it.
#
#   cmake -D TEST_EXECUTABLE=... -D CTEST_FILE=... -D LABEL=... [-D RESOURCE_LOCK=... [-D LOCKED_SUITES=a,b]]
#         [-D SPLIT_SUITES=a,b] -D WORKING_DIRECTORY=... -P ScanpaintListTests.cmake
cmake_minimum_required(VERSION 3.25)  # IN_LIST and the policies of the project, in script mode

execute_process(COMMAND "${TEST_EXECUTABLE}" --gtest_list_tests
                WORKING_DIRECTORY "${WORKING_DIRECTORY}"
                OUTPUT_VARIABLE output ERROR_VARIABLE error RESULT_VARIABLE result TIMEOUT 60)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "listing the tests of ${TEST_EXECUTABLE} failed (${result}):\n${output}\n${error}")
endif()

string(REPLACE "," ";" split_suites "${SPLIT_SUITES}")
string(REPLACE "," ";" locked_suites "${LOCKED_SUITES}")
set(common_properties "LABELS [==[${LABEL}]==] WORKING_DIRECTORY [==[${WORKING_DIRECTORY}]==]")

set(script "# Written by cmake/ScanpaintListTests.cmake from ${TEST_EXECUTABLE} --gtest_list_tests\n")
set(count 0)
string(REPLACE "\n" ";" lines "${output}")
foreach(line IN LISTS lines)
  if(line MATCHES "^([A-Za-z_][^ .]*)\\.")
    set(suite "${CMAKE_MATCH_1}")
    set(split FALSE)
    if(suite MATCHES "/" OR suite IN_LIST split_suites)
      set(split TRUE)
    endif()
    set(suite_registered FALSE)
    set(properties "${common_properties}")
    if(RESOURCE_LOCK AND (NOT locked_suites OR suite IN_LIST locked_suites))
      string(APPEND properties " RESOURCE_LOCK [==[${RESOURCE_LOCK}]==]")
    endif()
  elseif(line MATCHES "^  ([^ ]+)")
    set(test "${CMAKE_MATCH_1}")
    if(suite MATCHES "^DISABLED_" OR test MATCHES "^DISABLED_")
      continue()
    endif()
    if(split)
      set(name "${suite}.${test}")
      set(filter "${suite}.${test}")
    elseif(NOT suite_registered)
      set(name "${suite}")
      set(filter "${suite}.*")
      set(suite_registered TRUE)
    else()
      continue()
    endif()
    string(APPEND script "add_test([==[${name}]==] [==[${TEST_EXECUTABLE}]==] [==[--gtest_filter=${filter}]==])\n")
    string(APPEND script "set_tests_properties([==[${name}]==] PROPERTIES ${properties})\n")
    math(EXPR count "${count} + 1")
  endif()
endforeach()
if(count EQUAL 0)
  message(FATAL_ERROR "${TEST_EXECUTABLE} lists no tests:\n${output}")
endif()
file(WRITE "${CTEST_FILE}" "${script}")
