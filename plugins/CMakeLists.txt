# One folder per plugin library; each folder's CMakeLists.txt calls slvnav_add_plugin().
file(GLOB plugin_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT plugin_dirs)
# SLVNAV_ONLY_PLUGINS: optional list of plugin folders to build (a partial build for quick work on one area).
set(SLVNAV_ONLY_PLUGINS "" CACHE STRING "Build only these plugin folders (empty = all)")
# Folders of libraries that plugin folders link, with no plugin of their own: always added (partial builds too).
set(library_dirs slv_geometry csv_io)  # csv_io: its table reader is linked by cross_light_image
foreach(dir IN LISTS plugin_dirs)
  if(SLVNAV_ONLY_PLUGINS AND NOT dir IN_LIST SLVNAV_ONLY_PLUGINS AND NOT dir IN_LIST library_dirs)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The plugin index (engine/include/slvnav/engine/plugin_registry.hpp): build/plugins/slvnav_plugins.index lists each
# library's types, so that a run loads only the libraries its file uses. Rewritten whenever a plugin library or the
# program changes; a missing or stale index only makes the engine load the whole folder.
set(slvnav_index_plugins "")
foreach(dir IN LISTS plugin_dirs)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt OR
     (SLVNAV_ONLY_PLUGINS AND NOT dir IN_LIST SLVNAV_ONLY_PLUGINS))
    continue()
  endif()
  get_property(dir_targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS dir_targets)
    get_target_property(t_type ${t} TYPE)
    if(t_type STREQUAL "MODULE_LIBRARY")
      list(APPEND slvnav_index_plugins ${t})
    endif()
  endforeach()
endforeach()
if(TARGET slvnav AND slvnav_index_plugins)
  set(slvnav_index_file ${SLVNAV_PLUGIN_OUTPUT_DIRECTORY}/slvnav_plugins.index)
  set(slvnav_index_files "")
  foreach(t IN LISTS slvnav_index_plugins)
    list(APPEND slvnav_index_files $<TARGET_FILE:${t}>)
  endforeach()
  add_custom_command(OUTPUT ${slvnav_index_file}
    COMMAND $<TARGET_FILE:slvnav> plugins --write-index ${SLVNAV_PLUGIN_OUTPUT_DIRECTORY} --quiet
    DEPENDS slvnav ${slvnav_index_plugins} ${slvnav_index_files}
    COMMENT "Writing the plugin index ${slvnav_index_file}"
    VERBATIM)
  add_custom_target(slvnav_plugin_index ALL DEPENDS ${slvnav_index_file})
  # The installed folder gets its own index (installed files have their own times), after the libraries and the
  # program are installed (install rules run in the order they are declared, CMP0082).
  install(CODE "
    set(slvnav_prefix \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}\")
    execute_process(COMMAND \"\${slvnav_prefix}/${CMAKE_INSTALL_BINDIR}/slvnav\" plugins --write-index
                            \"\${slvnav_prefix}/${SLVNAV_PLUGIN_INSTALL_DIRECTORY}\" --quiet
                    RESULT_VARIABLE slvnav_index_rc)
    if(NOT slvnav_index_rc EQUAL 0)
      message(FATAL_ERROR \"slvnav plugins --write-index failed (\${slvnav_index_rc})\")
    endif()")
endif()
