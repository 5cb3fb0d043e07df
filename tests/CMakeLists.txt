# Test areas: one folder each (tests/<area>/CMakeLists.txt), using the two helpers below.
# Test plugins (deliberately broken ones among them) are never installed.
set(SLVNAV_PLUGIN_INSTALL_DIRECTORY "")
find_package(GTest REQUIRED)
include(GoogleTest)
if(SLVNAV_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Real data (EuRoC V1_01_easy) ship with the repository in config/euroc/V1_01_easy (its README says what each file is).
set(SLVNAV_EUROC_DIR "${PROJECT_SOURCE_DIR}/config/euroc/V1_01_easy")

# Labels: every test carries at least one of these four (slvnav_add_test refuses otherwise), so that
#   ctest --test-dir build -L unit          is the quick run (one component in process, seconds in all), and
#   ctest --test-dir build                  stays the whole suite;
# * unit: quick tests of one library or of the engine's own logic on small inputs, test plugins only (a component
#   test that takes more than a few seconds, tests/cross_light_image, is labelled slow instead);
# * e2e: through the engine or the `slvnav` program with the real plugin modules (paper flight, EuRoC replays);
# * slow: a ctest entry that takes more than about 5 s on the 2-core build machine;
# * consistency: statistical filter consistency (NEES/NIS over seeds).
# Area labels (association, figures, fuzz, soak) may be added beside them; .ci/run leaves `soak` (the fault soak,
# tests/soak) out of its sanitizer suite.
set(SLVNAV_TEST_CATEGORIES unit e2e slow consistency)

# slvnav_add_test(<name> SOURCES <src>... [LIBRARIES <lib>...] [LABELS <label>...] [ONE_PROCESS]
#                 [SHARED_SETUP <suite>...])
# Every test gets the label "unit" unless LABELS names others.
# ONE_PROCESS: one ctest entry for the whole executable instead of one per test case, for suites whose expensive
# SetUpTestSuite (a 20-seed Monte Carlo) every case shares: ctest would otherwise run it once per case.
# SHARED_SETUP: the same for the named GoogleTest suites only: one ctest entry <name>.<suite> each (all its cases
# in one process, so its SetUpTestSuite runs once), while the executable's other cases stay one entry each (and
# run in parallel with it).
function(slvnav_add_test name)
  cmake_parse_arguments(ARG "ONE_PROCESS" "" "SOURCES;LIBRARIES;LABELS;SHARED_SETUP" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  set(category "")
  foreach(label IN LISTS ARG_LABELS)
    if(label IN_LIST SLVNAV_TEST_CATEGORIES)
      set(category ${label})
    endif()
  endforeach()
  if(NOT category)
    message(FATAL_ERROR "slvnav_add_test(${name}): LABELS '${ARG_LABELS}' name none of ${SLVNAV_TEST_CATEGORIES} "
                        "(tests/CMakeLists.txt says which applies)")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARG_LIBRARIES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
  target_compile_definitions(${name} PRIVATE
    SLVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SLVNAV_BINARY_DIR="${PROJECT_BINARY_DIR}"
    SLVNAV_EUROC_DIR="${SLVNAV_EUROC_DIR}"
    SLVNAV_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  slvnav_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  if(ARG_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
    return()
  endif()
  set(others "")
  foreach(suite IN LISTS ARG_SHARED_SETUP)
    add_test(NAME ${name}.${suite} COMMAND ${name} --gtest_filter=${suite}.* WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(${name}.${suite} PROPERTIES LABELS "${ARG_LABELS}")
    list(APPEND others ${suite}.*)
  endforeach()
  set(filter "")
  if(others)
    list(JOIN others ":" others)
    set(filter TEST_FILTER "-${others}")
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_BINARY_DIR} DISCOVERY_TIMEOUT 60 ${filter}
                       PROPERTIES LABELS "${ARG_LABELS}")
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
    SLVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SLVNAV_EUROC_DIR="${SLVNAV_EUROC_DIR}")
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
