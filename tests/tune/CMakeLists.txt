# `slvnav tune` (engine/include/slvnav/engine/tune.hpp): the tune: block's checks (data/invalid, each fixture's
# "# expect:" lines), the searches on synthetic objectives, and tuning on the engine's test plugins (data/base.yaml).
slvnav_add_test(test_tune SOURCES test_tune.cpp
  LIBRARIES slvnav::engine Boost::filesystem nlohmann_json::nlohmann_json)
target_compile_definitions(test_tune PRIVATE
  SLVNAV_TEST_PLUGIN_ROOT="${PROJECT_BINARY_DIR}/tests/plugins"
  SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_tune slvnav slvnav_test_plugins)
