# Figures of a comparison (engine/scripts/slvnav_plot.py): run under Debian's python3, which is the interpreter the
# engine calls (a pyenv python3 earlier on PATH usually has no matplotlib). check_figures.py runs the script on a
# subsampled paper run (data/paper_run, made by data/make_fixture.py) and on damaged copies of it.
find_program(DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DEBIAN_PYTHON)
  message(STATUS "tests/figures: /usr/bin/python3 not found; figures_plot test skipped")
  return()
endif()

execute_process(COMMAND ${DEBIAN_PYTHON} -c "import matplotlib, numpy"
                RESULT_VARIABLE slvnav_figures_import_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT slvnav_figures_import_rc EQUAL 0)
  message(STATUS "tests/figures: ${DEBIAN_PYTHON} has no matplotlib/numpy (apt-get install python3-matplotlib "
                 "python3-numpy); figures_plot will report as skipped")
endif()

add_test(NAME figures_plot
         COMMAND ${DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_figures.py
                 ${PROJECT_SOURCE_DIR}/engine/scripts/slvnav_plot.py ${CMAKE_CURRENT_SOURCE_DIR}/data/paper_run)
# check_figures.py exits 77 when matplotlib cannot be imported at test time.
set_tests_properties(figures_plot PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "figures;python;e2e;slow")
