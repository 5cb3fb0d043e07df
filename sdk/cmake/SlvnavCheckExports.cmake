# cmake -DNM=<nm> -DLIBRARY=<module> -P SlvnavCheckExports.cmake
#
# Fails (non-zero exit, naming the file and the symbols) unless the dynamic symbol table of LIBRARY defines exactly
# the two manifest functions of slvnav/register.hpp. Run by slvnav_add_plugin() after each link of a plugin, and
# by the test sdk.plugin_export_check on a library that exports more.
cmake_minimum_required(VERSION 3.25)  # policies (IN_LIST) of a script run with -P
if(NOT NM OR NOT LIBRARY)
  message(FATAL_ERROR "SlvnavCheckExports.cmake: pass -DNM=<nm> -DLIBRARY=<plugin module>")
endif()
execute_process(COMMAND ${NM} -D --defined-only ${LIBRARY}
                OUTPUT_VARIABLE nm_out ERROR_VARIABLE nm_err RESULT_VARIABLE nm_rc)
if(NOT nm_rc EQUAL 0)
  message(FATAL_ERROR "${LIBRARY}: `${NM} -D --defined-only` failed (${nm_rc}): ${nm_err}")
endif()
set(expected slvnav_plugin_abi slvnav_plugin_manifest)
set(found "")
set(extra "")
string(REPLACE "\n" ";" lines "${nm_out}")
foreach(line IN LISTS lines)
  # "<address> <type> <name>[@version]"; version-node lines (type A) are not symbols of the code.
  if(NOT line MATCHES "^[0-9a-fA-F]* +([A-Za-z]) +([^ @]+)")
    continue()
  endif()
  if(CMAKE_MATCH_1 STREQUAL "A")
    continue()
  endif()
  if(CMAKE_MATCH_2 IN_LIST expected)
    list(APPEND found ${CMAKE_MATCH_2})
  else()
    list(APPEND extra ${CMAKE_MATCH_2})
  endif()
endforeach()
set(missing "")
foreach(name IN LISTS expected)
  if(NOT name IN_LIST found)
    list(APPEND missing ${name})
  endif()
endforeach()
if(extra OR missing)
  list(LENGTH extra extra_count)
  list(SUBLIST extra 0 10 extra_head)
  list(JOIN extra_head " " extra_text)
  list(JOIN missing " " missing_text)
  message(FATAL_ERROR "${LIBRARY}: a slvnav plugin must export exactly slvnav_plugin_abi and "
                      "slvnav_plugin_manifest; it exports ${extra_count} other symbol(s) [${extra_text}] and lacks "
                      "[${missing_text}] (fix: build it with slvnav_add_plugin() and register with "
                      "SLVNAV_PLUGIN_LIBRARY)")
endif()
