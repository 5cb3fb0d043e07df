# Citations of docs/ resolve inside the repository (check_citations.py, standard-library Python only, so any
# python3 will do). docs_citations scans the source tree; docs_citations_selftest checks that the scan fails, naming
# file:line, on a tree with deliberately bad citations.
find_program(SLVNAV_DOCS_PYTHON NAMES python3)
if(NOT SLVNAV_DOCS_PYTHON)
  message(STATUS "tests/docs: python3 not found; docs_citations tests not registered")
  return()
endif()
add_test(NAME docs_citations
         COMMAND ${SLVNAV_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_citations.py --root ${PROJECT_SOURCE_DIR})
add_test(NAME docs_citations_selftest COMMAND ${SLVNAV_DOCS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_citations.py --self-test)
set_tests_properties(docs_citations docs_citations_selftest PROPERTIES LABELS "unit;docs;python" TIMEOUT 60)
