slvnav_add_test(test_slv_models_relative_pose_paper SOURCES test_relative_pose_paper.cpp
  LIBRARIES slvnav_slv_models_core)
# Shared test helper (builds Params from a ParamSpec's defaults) lives with the filter tests.
target_include_directories(test_slv_models_relative_pose_paper PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../filters/support)

# The sensor-derived models: the cross_light test helper converts px/m/deg defaults to SI.
slvnav_add_test(test_slv_models_floor_pattern_pose SOURCES test_floor_pattern_pose.cpp
  LIBRARIES slvnav_slv_models_core slvnav_filters_core)
target_include_directories(test_slv_models_floor_pattern_pose PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../cross_light)
slvnav_add_test(test_slv_models_floor_features_pose SOURCES test_floor_features_pose.cpp LIBRARIES slvnav_slv_models_core)
target_include_directories(test_slv_models_floor_features_pose PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../cross_light)
slvnav_add_test(test_slv_models_pixel_measurement SOURCES test_pixel_measurement.cpp LIBRARIES slvnav_slv_models_core)
target_include_directories(test_slv_models_pixel_measurement PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../cross_light)
slvnav_add_test(test_slv_models_relative_pose_clone SOURCES test_relative_pose_clone.cpp
  LIBRARIES slvnav_slv_models_core slvnav_filters_core)
target_include_directories(test_slv_models_relative_pose_clone PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../cross_light)
slvnav_add_benchmark(bench_slv_models SOURCES bench_slv_models.cpp LIBRARIES slvnav_slv_models_core slvnav_filters_core)
if(TARGET bench_slv_models)  # absent when SLVNAV_BUILD_BENCHMARKS is OFF
  target_include_directories(bench_slv_models PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../cross_light)
endif()
