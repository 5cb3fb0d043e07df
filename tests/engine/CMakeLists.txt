# Engine tests: config tree, parameter checks, graph validation (invalid fixtures), plugin loading (deliberately
# broken libraries), scheduler, outputs, and the `slvnav` program's exit codes.
set(test_plugin_root ${PROJECT_BINARY_DIR}/tests/plugins)
slvnav_add_plugin(slvnav_test_plugins SOURCES plugins/test_plugins.cpp OUTPUT_DIRECTORY ${test_plugin_root}/good)
# misbehaving and static_init load fine: they crash, exit or hang when run (the supervisor's fixtures).
set(broken_plugins wrong_abi bad_fingerprint struct_size debug_containers duplicate_type twice_in_library
                   null_param_name misbehaving static_init)
foreach(broken IN LISTS broken_plugins)
  slvnav_add_plugin(broken_${broken} SOURCES plugins/${broken}.cpp OUTPUT_DIRECTORY ${test_plugin_root}/${broken})
endforeach()
# libstdc++'s debug containers: other std::vector and std::map layouts, the same ABI version and fingerprint.
target_compile_definitions(broken_debug_containers PRIVATE _GLIBCXX_DEBUG)
# Not built with slvnav_add_plugin(), whose export check would refuse it: it exports some_function only.
add_library(broken_not_a_plugin MODULE plugins/not_a_plugin.cpp)
set_target_properties(broken_not_a_plugin PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${test_plugin_root}/not_a_plugin)
if(SLVNAV_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # clang's -fsanitize=function exports the type_info of some_function's type as well, and sdk.plugin_export_check
  # asserts the exact symbols this library exports.
  target_compile_options(broken_not_a_plugin PRIVATE -fno-sanitize=function)
endif()
list(APPEND broken_plugins not_a_plugin)
# A file that only looks like a library.
file(MAKE_DIRECTORY ${test_plugin_root}/garbage)
file(WRITE ${test_plugin_root}/garbage/garbage.so "this is not an ELF file\n")

slvnav_add_test(test_engine
  SOURCES test_config_tree.cpp test_params_check.cpp test_registry.cpp test_plugin_index.cpp test_graph.cpp
          test_runner.cpp test_cli.cpp test_monte_carlo_cli.cpp test_output_folder.cpp test_limits.cpp
          test_trajectory_metrics.cpp test_streamed_output.cpp test_text_format.cpp test_covariance_check.cpp
          test_supervisor.cpp test_row_queue.cpp
  LIBRARIES slvnav::engine Boost::filesystem)
# test_text_format.cpp, test_covariance_check.cpp and test_row_queue.cpp test internal engine headers (engine/src).
target_include_directories(test_engine PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_compile_definitions(test_engine PRIVATE
  SLVNAV_TEST_PLUGIN_ROOT="${test_plugin_root}"
  SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_engine slvnav slvnav_test_plugins)
foreach(broken IN LISTS broken_plugins)
  add_dependencies(test_engine broken_${broken})
endforeach()
# test_plugin_index.cpp works on a copy of this build's plugin folder (it skips with fewer than two libraries), and
# lists the indexed folder itself.
foreach(plugin slvnav_paper_sim slvnav_ins slvnav_filters slvnav_csv_io slvnav_plugin_index)
  if(TARGET ${plugin})
    add_dependencies(test_engine ${plugin})
  endif()
endforeach()

# The export check that slvnav_add_plugin() runs after each link (sdk/cmake/SlvnavCheckExports.cmake) accepts a
# plugin and refuses a library that exports another symbol (export_check.cmake).
add_test(NAME sdk.plugin_export_check
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DCHECK=${PROJECT_SOURCE_DIR}/sdk/cmake/SlvnavCheckExports.cmake
          -DGOOD=$<TARGET_FILE:slvnav_test_plugins> -DBAD=$<TARGET_FILE:broken_not_a_plugin>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/export_check.cmake)
set_tests_properties(sdk.plugin_export_check PROPERTIES LABELS unit)

# Rest-segment initialisation (engine/src/rest_init.cpp): synthetic segments, refusals, the initial_state keys, and
# the shipped EuRoC V1_01 replay, which needs the csv_io and ins_error_model plugins of this build.
slvnav_add_test(test_rest_init SOURCES test_rest_init.cpp
  LIBRARIES slvnav::engine Boost::filesystem nlohmann_json::nlohmann_json LABELS e2e)
target_compile_definitions(test_rest_init PRIVATE SLVNAV_TEST_PLUGIN_ROOT="${test_plugin_root}")
add_dependencies(test_rest_init slvnav_test_plugins)
foreach(plugin slvnav_csv_io slvnav_ins)
  if(TARGET ${plugin})
    add_dependencies(test_rest_init ${plugin})
  endif()
endforeach()

# The time-offset estimator of `slvnav time-offset` on synthetic streams, and the subcommand on the shipped
# EuRoC data (with the real csv_io plugin from the build's plugin folder).
slvnav_add_test(test_time_offset SOURCES test_time_offset.cpp test_time_offset_cli.cpp
  LIBRARIES slvnav::engine Boost::filesystem LABELS e2e slow)
target_compile_definitions(test_time_offset PRIVATE SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_time_offset slvnav slvnav_csv_io)

# Real-log replays through the program with the real csv_io plugin: EuRoC folders, and a reference that does not
# overlap the IMU (refused by the scenario, scenario.cpp).
slvnav_add_test(test_replay_data SOURCES test_replay_data.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS e2e)
target_compile_definitions(test_replay_data PRIVATE
  SLVNAV_TEST_PLUGIN_ROOT="${test_plugin_root}"
  SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_replay_data slvnav slvnav_csv_io slvnav_test_plugins)

# Every ```yaml example of every README validates with this build's plugins (test_readme_examples.cpp's markers).
slvnav_add_test(test_readme_examples SOURCES test_readme_examples.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS e2e)
target_compile_definitions(test_readme_examples PRIVATE SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_readme_examples slvnav)
foreach(plugin slvnav_paper_sim slvnav_ins slvnav_filters slvnav_csv_io slvnav_cross_light slvnav_slv_models
               slvnav_pose_aiding slvnav_plugin_index)
  if(TARGET ${plugin})
    add_dependencies(test_readme_examples ${plugin})
  endif()
endforeach()

# `slvnav config` (effective_config.hpp): every shipped configuration's effective form builds the same plan.
slvnav_add_test(test_effective_config SOURCES test_effective_config.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS e2e)
target_compile_definitions(test_effective_config PRIVATE SLVNAV_EXE="$<TARGET_FILE:slvnav>"
                                                    SLVNAV_TEST_PLUGIN_ROOT="${test_plugin_root}")
add_dependencies(test_effective_config slvnav)
foreach(plugin slvnav_paper_sim slvnav_ins slvnav_filters slvnav_csv_io slvnav_cross_light slvnav_slv_models
               slvnav_pose_aiding slvnav_cross_light_image slvnav_slv_geometry slvnav_plugin_index)
  if(TARGET ${plugin})
    add_dependencies(test_effective_config ${plugin})
  endif()
endforeach()

# output.frame: trajectory files and reference.* in the body's or a sensor's frame, on the shipped EuRoC replay.
slvnav_add_test(test_output_frames SOURCES test_output_frames.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS e2e)
target_compile_definitions(test_output_frames PRIVATE SLVNAV_TEST_PLUGIN_ROOT="${test_plugin_root}")
foreach(plugin slvnav_csv_io slvnav_ins slvnav_paper_sim slvnav_cross_light slvnav_filters slvnav_slv_models)
  if(TARGET ${plugin})
    add_dependencies(test_output_frames ${plugin})
  endif()
endforeach()

# Sharded Monte Carlo (shard.hpp, slurm.hpp): shards merged equal the single run byte for byte, merge's refusals,
# the options, and the Slurm scripts run by hand. The cluster itself: tests/slurm.
slvnav_add_test(test_shard SOURCES test_shard.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS e2e slow SHARED_SETUP ShardTest)
target_compile_definitions(test_shard PRIVATE SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_shard slvnav)
foreach(plugin slvnav_paper_sim slvnav_ins slvnav_filters slvnav_cross_light slvnav_slv_models slvnav_plugin_index)
  if(TARGET ${plugin})
    add_dependencies(test_shard ${plugin})
  endif()
endforeach()

# The bounded engine (issue 11 item 1): the spool's round trips on the test plugins, and the program's peak memory
# over a 60 s and a 600 s flight (the real plugins; about 2 s), hence e2e.
slvnav_add_test(test_bounded_memory SOURCES test_bounded_memory.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS e2e)
target_include_directories(test_bounded_memory PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_compile_definitions(test_bounded_memory PRIVATE
  SLVNAV_TEST_PLUGIN_ROOT="${test_plugin_root}"
  SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_bounded_memory slvnav slvnav_test_plugins)
foreach(plugin slvnav_paper_sim slvnav_ins slvnav_filters slvnav_slv_models slvnav_cross_light slvnav_pose_aiding)
  if(TARGET ${plugin})
    add_dependencies(test_bounded_memory ${plugin})
  endif()
endforeach()
