# cmake -DNM=<nm> -DCHECK=<SlvnavCheckExports.cmake> -DGOOD=<plugin> -DBAD=<library> -P export_check.cmake
#
# The export check slvnav_add_plugin() runs after each link must accept a plugin built with it (GOOD) and refuse a
# library that exports another symbol and lacks the manifest functions (BAD: some_function only), naming them.
cmake_minimum_required(VERSION 3.25)
foreach(var NM CHECK GOOD BAD)
  if(NOT ${var})
    message(FATAL_ERROR "export_check.cmake: -D${var}=... is required")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -DNM=${NM} -DLIBRARY=${GOOD} -P ${CHECK}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the export check refused ${GOOD}:\n${out}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -DNM=${NM} -DLIBRARY=${BAD} -P ${CHECK}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(rc EQUAL 0)
  message(FATAL_ERROR "the export check accepted ${BAD}")
endif()
string(REGEX REPLACE "[ \t\r\n]+" " " flat "${out}")  # CMake wraps long messages
get_filename_component(bad_name ${BAD} NAME)
foreach(expect "${bad_name}: a slvnav plugin must export exactly slvnav_plugin_abi and slvnav_plugin_manifest"
               "exports 1 other symbol(s) [some_function]" "lacks [slvnav_plugin_abi slvnav_plugin_manifest]")
  string(FIND "${flat}" "${expect}" pos)
  if(pos EQUAL -1)
    message(FATAL_ERROR "the export check's message lacks '${expect}':\n${out}")
  endif()
endforeach()
