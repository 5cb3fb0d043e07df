# libFuzzer targets (-DSLVNAV_FUZZ=ON: clang, in the sanitized build; CMakeLists.txt refuses anything else), in
# BUILD/fuzz/: the YAML graph loader, the CSV table parser, the CSV sources, the image decoder + detector. run.sh runs
# them (README, "Fuzzing"); .ci/run fuzzes each for a bounded time. Each gets a ctest entry fuzz.<target>.seeds that
# runs every seed and fixture once, so that the corpus and every crash found stay regression tests of this build.
if(NOT SLVNAV_FUZZ)
  return()
endif()
include(${PROJECT_SOURCE_DIR}/plugins/cross_light_image/cmake/SlvnavOpenCV.cmake)

# Coverage feedback (libFuzzer's counters and comparison hooks) from the code under test only. The tests and programs
# that link these libraries run the hooks as the sanitizer runtime's no-ops; instrumenting the whole build would slow
# every sanitized test for nothing.
foreach(lib slvnav_params slvnav_engine slvnav_csv_io_core slvnav_cross_light_image_core slvnav_slv_geometry)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()

# slvnav_add_fuzzer(<name> SOURCES <src>... LIBRARIES <lib>... LABELS <label>...)
function(slvnav_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBRARIES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  slvnav_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_test(NAME fuzz.${name}.seeds COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${PROJECT_BINARY_DIR} 0 ${name})
  set_tests_properties(fuzz.${name}.seeds PROPERTIES LABELS "fuzz;${ARG_LABELS}" TIMEOUT 300)
endfunction()

# Loads the build's real plugin modules (their manifests): e2e by tests/CMakeLists.txt's labels.
slvnav_add_fuzzer(fuzz_config_graph SOURCES fuzz_config_graph.cpp
                  LIBRARIES slvnav::engine yaml-cpp::yaml-cpp LABELS e2e)
target_compile_definitions(fuzz_config_graph PRIVATE SLVNAV_FUZZ_PLUGIN_DIR="${SLVNAV_BUILD_PLUGIN_DIR}")
foreach(plugin slvnav_paper_sim slvnav_ins slvnav_filters slvnav_slv_models slvnav_cross_light slvnav_pose_aiding
               slvnav_csv_io slvnav_cross_light_image)
  if(TARGET ${plugin})
    add_dependencies(fuzz_config_graph ${plugin})
  endif()
endforeach()
slvnav_add_fuzzer(fuzz_csv_table SOURCES fuzz_csv_table.cpp LIBRARIES slvnav_csv_io_core slvnav::testing LABELS unit)
slvnav_add_fuzzer(fuzz_csv_readers SOURCES fuzz_csv_readers.cpp LIBRARIES slvnav_csv_io_core slvnav::testing
                  LABELS unit)
slvnav_add_fuzzer(fuzz_image SOURCES fuzz_image.cpp
                  LIBRARIES slvnav_cross_light_image_core slvnav_slv_geometry slvnav_opencv::imgcodecs LABELS unit)

# Writes tests/fuzz/corpus/fuzz_image (make_image_seeds.cpp says how): built on request only (`--target make_image_seeds`).
add_executable(make_image_seeds EXCLUDE_FROM_ALL make_image_seeds.cpp)
target_link_libraries(make_image_seeds PRIVATE slvnav_cross_light_image_core slvnav_slv_geometry
                                               slvnav_opencv::imgcodecs)
slvnav_warnings(make_image_seeds)
set_target_properties(make_image_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
