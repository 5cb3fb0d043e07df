cmake_minimum_required(VERSION 3.25)
project(slvnav VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Plugin-based IMU + cross-structured-light navigation engine")

option(SLVNAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SLVNAV_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SLVNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SLVNAV_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; needs SLVNAV_SANITIZE)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SlvnavWarnings)

# Sanitizers apply to every target of this build (engine, plugins, tests) so that they agree on the runtime.
if(SLVNAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SLVNAV_FUZZ AND NOT (CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND SLVNAV_SANITIZE))
  # libFuzzer ships with clang only, and a fuzzer without ASan/UBSan finds only the crashes that crash anyway.
  message(FATAL_ERROR "SLVNAV_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14) and -DSLVNAV_SANITIZE=ON")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
if(NOT TARGET yaml-cpp::yaml-cpp)
  add_library(yaml-cpp::yaml-cpp ALIAS yaml-cpp)  # Debian 12 ships yaml-cpp 0.7, which exports only `yaml-cpp`
endif()
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# NLopt's C++ API for `slvnav tune` (engine/src/tune.cpp): Debian ships two NLoptConfig.cmake (nlopt, nlopt_cxx)
# under one package name, so find_package could pick either; pkg-config names the C++ one.
find_package(PkgConfig REQUIRED)
pkg_check_modules(NLOPT_CXX REQUIRED IMPORTED_TARGET nlopt_cxx>=2.7)

# Where the build puts plugin libraries and programs; the engine finds plugins relative to its own executable.
set(SLVNAV_BUILD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
set(SLVNAV_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_LIBDIR}/slvnav/plugins)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_subdirectory(sdk)
include(${CMAKE_CURRENT_SOURCE_DIR}/sdk/cmake/SlvnavPlugin.cmake)
set(SLVNAV_PLUGIN_OUTPUT_DIRECTORY ${SLVNAV_BUILD_PLUGIN_DIR})
set(SLVNAV_PLUGIN_INSTALL_DIRECTORY ${SLVNAV_INSTALL_PLUGIN_DIR})
add_subdirectory(engine)
add_subdirectory(plugins)

if(SLVNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
