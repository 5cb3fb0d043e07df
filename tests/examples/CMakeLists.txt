# The out-of-tree plugin example, built and loaded exactly as a third party would (install, find_package, load).
add_test(NAME examples.out_of_tree_plugin
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree_plugin.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
          ${CMAKE_CXX_COMPILER})
set_tests_properties(examples.out_of_tree_plugin PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE
                                                         LABELS "e2e;slow")
