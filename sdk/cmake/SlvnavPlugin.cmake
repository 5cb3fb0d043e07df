# slvnav_add_plugin(<name> SOURCES <src>... [LIBRARIES <lib>...] [OUTPUT_DIRECTORY <dir>])
#
# Builds a plugin library the engine can load: a MODULE library named <name>.so, linked against slvnav::sdk,
# with hidden visibility so that only the two extern "C" manifest functions are exported. Used in-tree and by
# third parties after find_package(slvnav). OUTPUT_DIRECTORY defaults to SLVNAV_PLUGIN_OUTPUT_DIRECTORY if set.
# In-tree plugins are installed to SLVNAV_PLUGIN_INSTALL_DIRECTORY when that variable is set.
function(slvnav_add_plugin name)
  cmake_parse_arguments(ARG "" "OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "slvnav_add_plugin(${name}): SOURCES is required")
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE slvnav::sdk ${ARG_LIBRARIES})
  target_compile_features(${name} PRIVATE cxx_std_17)
  set_target_properties(${name} PROPERTIES
    PREFIX ""
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_link_options(${name} PRIVATE -Wl,--no-undefined)  # a missing symbol fails the build, not the load
  endif()
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIRECTORY})
  elseif(SLVNAV_PLUGIN_OUTPUT_DIRECTORY)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SLVNAV_PLUGIN_OUTPUT_DIRECTORY})
  endif()
  if(SLVNAV_PLUGIN_INSTALL_DIRECTORY)
    install(TARGETS ${name} LIBRARY DESTINATION ${SLVNAV_PLUGIN_INSTALL_DIRECTORY})
  endif()
endfunction()
