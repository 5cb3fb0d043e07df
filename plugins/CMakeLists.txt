# One folder per plugin library; each folder's CMakeLists.txt calls slvnav_add_plugin().
file(GLOB plugin_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT plugin_dirs)
# SLVNAV_ONLY_PLUGINS: optional list of plugin folders to build (a partial build for quick work on one area).
set(SLVNAV_ONLY_PLUGINS "" CACHE STRING "Build only these plugin folders (empty = all)")
# Folders of libraries that plugin folders link, with no plugin of their own: always added (partial builds too).
set(library_dirs slv_geometry)
foreach(dir IN LISTS plugin_dirs)
  if(SLVNAV_ONLY_PLUGINS AND NOT dir IN_LIST SLVNAV_ONLY_PLUGINS AND NOT dir IN_LIST library_dirs)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
