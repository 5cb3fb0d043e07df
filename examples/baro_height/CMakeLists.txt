# A third-party plugin built out of tree against the installed slvnav SDK:
#   cmake -S examples/baro_height -B build-baro -DCMAKE_PREFIX_PATH=<slvnav install prefix>
#   cmake --build build-baro && ctest --test-dir build-baro
# then load it with `--plugin-path build-baro` (or install it into ${SLVNAV_PLUGIN_INSTALL_DIR}).
cmake_minimum_required(VERSION 3.25)
project(slvnav_baro_height VERSION 1.0.0 LANGUAGES CXX)

find_package(slvnav 0.1 REQUIRED)
slvnav_add_plugin(slvnav_baro_height SOURCES baro_height.cpp OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Its unit test, with the SDK's test kit (slvnav::testing) and GoogleTest.
option(BARO_HEIGHT_TESTS "Build the plugin's unit test" ON)
if(BARO_HEIGHT_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_executable(test_baro_height test_baro_height.cpp)
  target_link_libraries(test_baro_height PRIVATE slvnav::sdk slvnav::testing GTest::gtest_main)
  add_test(NAME test_baro_height COMMAND test_baro_height)
endif()
