# The engine: plugin loader, YAML graph, scheduler, runner, evaluation, writers (library slvnav::engine) and the
# `slvnav` command-line program.
file(GLOB engine_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER engine_sources EXCLUDE REGEX ".*/main\\.cpp$")
# The parameter checker and the YAML reader: the engine's, and the SDK test kit's (slvnav::testing), so that a
# plugin's unit test sees the values and messages a user would.
set(params_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/config_tree.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/params_check.cpp
                   ${CMAKE_CURRENT_SOURCE_DIR}/src/errors.cpp)
list(REMOVE_ITEM engine_sources ${params_sources})
# The atomically swapped output folder (output_folder.hpp): the engine's, and that of a plugin writing a folder of
# its own (cross_light_renderer's write_folder), hence a static library of position-independent code.
list(REMOVE_ITEM engine_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/output_folder.cpp)
if(engine_sources)
  add_library(slvnav_params STATIC ${params_sources})
  set_target_properties(slvnav_params PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME params)
  target_include_directories(slvnav_params PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(slvnav_params PUBLIC slvnav::sdk PRIVATE yaml-cpp::yaml-cpp Boost::filesystem)
  slvnav_warnings(slvnav_params)

  add_library(slvnav_testing STATIC ${CMAKE_CURRENT_SOURCE_DIR}/testing/testing.cpp)
  add_library(slvnav::testing ALIAS slvnav_testing)
  set_target_properties(slvnav_testing PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME testing)
  target_link_libraries(slvnav_testing PUBLIC slvnav::sdk PRIVATE slvnav_params)
  if(SLVNAV_SANITIZE)
    # Instrumented static code needs the sanitizer runtimes in whatever links it (an installed SDK's out-of-tree test).
    target_link_options(slvnav_testing INTERFACE -fsanitize=address,undefined)
  endif()
  slvnav_warnings(slvnav_testing)
  install(TARGETS slvnav_params slvnav_testing EXPORT slvnavTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

  add_library(slvnav_output_folder STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/output_folder.cpp)
  set_target_properties(slvnav_output_folder PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(slvnav_output_folder PUBLIC slvnav_params Boost::filesystem)
  slvnav_warnings(slvnav_output_folder)

  add_library(slvnav_engine STATIC ${engine_sources})
  add_library(slvnav::engine ALIAS slvnav_engine)
  target_include_directories(slvnav_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(slvnav_engine PUBLIC slvnav::sdk slvnav_params slvnav_output_folder
                                      PRIVATE yaml-cpp::yaml-cpp Boost::filesystem nlohmann_json::nlohmann_json
                                              Threads::Threads ${CMAKE_DL_LIBS} PkgConfig::NLOPT_CXX)
  target_compile_definitions(slvnav_engine PRIVATE
    SLVNAV_VERSION="${PROJECT_VERSION}"
    SLVNAV_INSTALL_PLUGIN_SUBDIR="${SLVNAV_INSTALL_PLUGIN_DIR}")
  slvnav_warnings(slvnav_engine)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
    add_executable(slvnav ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
    target_link_libraries(slvnav PRIVATE slvnav::engine Boost::filesystem)
    target_compile_definitions(slvnav PRIVATE SLVNAV_VERSION="${PROJECT_VERSION}"
                                              SLVNAV_SOURCE_SCRIPT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scripts")
    slvnav_warnings(slvnav)
    install(TARGETS slvnav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/scripts/slvnav_plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/slvnav OPTIONAL)
  endif()
endif()
