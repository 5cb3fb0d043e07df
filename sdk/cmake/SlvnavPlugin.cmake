# slvnav_add_plugin(<name> SOURCES <src>... [LIBRARIES <lib>...] [OUTPUT_DIRECTORY <dir>])
#
# Builds a plugin library the engine can load: a MODULE library named <name>.so, linked against slvnav::sdk, that
# exports only the two extern "C" manifest functions of slvnav/register.hpp. Used in-tree and by third parties
# after find_package(slvnav), so both get the same defaults:
# * hidden visibility (CXX_VISIBILITY_PRESET hidden, VISIBILITY_INLINES_HIDDEN) on the module and on every static
#   or object library of this project it links, directly or through other such libraries (a plugin's *_core);
# * an export list (slvnav_plugin_exports.map) on ELF platforms, so that not even code compiled elsewhere with
#   default visibility (the SDK's role classes, SLVNAV_API) leaves the module;
# * a check after each link (SlvnavCheckExports.cmake, `nm -D --defined-only`) that fails the build when the
#   module exports anything else or lacks one of the two.
# OUTPUT_DIRECTORY defaults to SLVNAV_PLUGIN_OUTPUT_DIRECTORY if set. In-tree plugins are installed to
# SLVNAV_PLUGIN_INSTALL_DIRECTORY when that variable is set.
set_property(GLOBAL PROPERTY SLVNAV_PLUGIN_CMAKE_DIR ${CMAKE_CURRENT_LIST_DIR})

# Hidden visibility for the non-imported static and object libraries among <libs> and their own link libraries.
function(_slvnav_hide_linked_libraries)
  foreach(lib IN LISTS ARGN)
    if(NOT TARGET ${lib})
      continue()  # a plain library name, a linker flag or a generator expression
    endif()
    get_target_property(aliased ${lib} ALIASED_TARGET)
    if(aliased)
      set(lib ${aliased})
    endif()
    get_target_property(imported ${lib} IMPORTED)
    get_target_property(type ${lib} TYPE)
    get_target_property(done ${lib} _SLVNAV_HIDDEN)
    if(imported OR done OR NOT type MATCHES "^(STATIC|OBJECT)_LIBRARY$")
      continue()
    endif()
    set_target_properties(${lib} PROPERTIES
      CXX_VISIBILITY_PRESET hidden
      VISIBILITY_INLINES_HIDDEN ON
      _SLVNAV_HIDDEN ON)
    get_target_property(deps ${lib} LINK_LIBRARIES)
    if(deps)
      _slvnav_hide_linked_libraries(${deps})
    endif()
  endforeach()
endfunction()

function(slvnav_add_plugin name)
  cmake_parse_arguments(ARG "" "OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "slvnav_add_plugin(${name}): SOURCES is required")
  endif()
  get_property(cmake_dir GLOBAL PROPERTY SLVNAV_PLUGIN_CMAKE_DIR)
  add_library(${name} MODULE ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE slvnav::sdk ${ARG_LIBRARIES})
  target_compile_features(${name} PRIVATE cxx_std_17)
  set_target_properties(${name} PROPERTIES
    PREFIX ""
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    POSITION_INDEPENDENT_CODE ON)
  _slvnav_hide_linked_libraries(${ARG_LIBRARIES})
  # A missing symbol fails the build, not the load. Not in slvnav's own sanitized clang build: clang links the
  # sanitizer runtimes into programs only, and a module takes their symbols from the program that loads it (the
  # unsanitized build keeps the check).
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND NOT (CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND SLVNAV_SANITIZE))
    target_link_options(${name} PRIVATE -Wl,--no-undefined)
  endif()
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND NOT APPLE AND NOT WIN32)
    target_link_options(${name} PRIVATE "-Wl,--version-script=${cmake_dir}/slvnav_plugin_exports.map")
    set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${cmake_dir}/slvnav_plugin_exports.map)
    if(CMAKE_NM)
      add_custom_command(TARGET ${name} POST_BUILD
        COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIBRARY=$<TARGET_FILE:${name}>
                -P ${cmake_dir}/SlvnavCheckExports.cmake
        VERBATIM)
    else()
      message(WARNING "slvnav_add_plugin(${name}): no nm found (CMAKE_NM), the exported symbols are not checked")
    endif()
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
