# Engine tests: config tree, parameter checks, graph validation (invalid fixtures), plugin loading (deliberately
# broken libraries), scheduler, outputs, and the `slvnav` program's exit codes.
set(test_plugin_root ${PROJECT_BINARY_DIR}/tests/plugins)
slvnav_add_plugin(slvnav_test_plugins SOURCES plugins/test_plugins.cpp OUTPUT_DIRECTORY ${test_plugin_root}/good)
foreach(broken wrong_abi bad_fingerprint not_a_plugin duplicate_type)
  slvnav_add_plugin(broken_${broken} SOURCES plugins/${broken}.cpp OUTPUT_DIRECTORY ${test_plugin_root}/${broken})
endforeach()
# A file that only looks like a library.
file(MAKE_DIRECTORY ${test_plugin_root}/garbage)
file(WRITE ${test_plugin_root}/garbage/garbage.so "this is not an ELF file\n")

slvnav_add_test(test_engine
  SOURCES test_config_tree.cpp test_params_check.cpp test_registry.cpp test_graph.cpp test_runner.cpp test_cli.cpp
  LIBRARIES slvnav::engine Boost::filesystem)
target_compile_definitions(test_engine PRIVATE
  SLVNAV_TEST_PLUGIN_ROOT="${test_plugin_root}"
  SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_engine slvnav slvnav_test_plugins broken_wrong_abi broken_bad_fingerprint broken_not_a_plugin
                 broken_duplicate_type)
