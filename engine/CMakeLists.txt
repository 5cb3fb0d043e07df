# The engine: plugin loader, YAML graph, scheduler, runner, evaluation, writers (library slvnav::engine) and the
# `slvnav` command-line program.
file(GLOB engine_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER engine_sources EXCLUDE REGEX ".*/main\\.cpp$")
if(engine_sources)
  add_library(slvnav_engine STATIC ${engine_sources})
  add_library(slvnav::engine ALIAS slvnav_engine)
  target_include_directories(slvnav_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(slvnav_engine PUBLIC slvnav::sdk
                                      PRIVATE yaml-cpp::yaml-cpp Boost::filesystem nlohmann_json::nlohmann_json
                                              Threads::Threads ${CMAKE_DL_LIBS})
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
