# Test areas: one folder each (tests/<area>/CMakeLists.txt), using the two helpers below.
# Test plugins (deliberately broken ones among them) are never installed.
set(SLVNAV_PLUGIN_INSTALL_DIRECTORY "")
find_package(GTest REQUIRED)
include(GoogleTest)
if(SLVNAV_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Shared data (EuRoC V1_01) lives beside the repository in ../shared; tests that need it skip when it is absent.
set(SLVNAV_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Folder holding shared/data (EuRoC)")
get_filename_component(SLVNAV_SHARED_DIR_ABS "${SLVNAV_SHARED_DIR}" ABSOLUTE)

# slvnav_add_test(<name> SOURCES <src>... [LIBRARIES <lib>...] [LABELS <label>...] [ONE_PROCESS])
# Every test gets the label "unit" unless LABELS names others (ctest -L association runs one group alone).
# ONE_PROCESS: one ctest entry for the whole executable instead of one per test case, for suites whose expensive
# SetUpTestSuite (a 20-seed Monte Carlo) every case shares: ctest would otherwise run it once per case.
function(slvnav_add_test name)
  cmake_parse_arguments(ARG "ONE_PROCESS" "" "SOURCES;LIBRARIES;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARG_LIBRARIES})
  target_compile_definitions(${name} PRIVATE
    SLVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SLVNAV_BINARY_DIR="${PROJECT_BINARY_DIR}"
    SLVNAV_SHARED_DIR="${SLVNAV_SHARED_DIR_ABS}"
    SLVNAV_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  slvnav_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  if(ARG_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_BINARY_DIR} DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()

# slvnav_add_benchmark(<name> SOURCES <src>... [LIBRARIES <lib>...]); built only with SLVNAV_BUILD_BENCHMARKS.
function(slvnav_add_benchmark name)
  if(NOT SLVNAV_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARG_LIBRARIES})
  target_compile_definitions(${name} PRIVATE
    SLVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SLVNAV_SHARED_DIR="${SLVNAV_SHARED_DIR_ABS}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/benchmarks)
endfunction()

file(GLOB test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT test_dirs)
set(SLVNAV_ONLY_TESTS "" CACHE STRING "Build only these test folders (empty = all)")
foreach(dir IN LISTS test_dirs)
  if(SLVNAV_ONLY_TESTS AND NOT dir IN_LIST SLVNAV_ONLY_TESTS)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
