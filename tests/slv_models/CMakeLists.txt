# Model Params come from the SDK test kit (slvnav::testing), as the engine would build them.
slvnav_add_test(test_slv_models_relative_pose_paper SOURCES test_relative_pose_paper.cpp
  LIBRARIES slvnav_slv_models_core slvnav::testing)
slvnav_add_test(test_slv_models_floor_pattern_pose SOURCES test_floor_pattern_pose.cpp
  LIBRARIES slvnav_slv_models_core slvnav_filters_core slvnav::testing)
slvnav_add_test(test_slv_models_floor_features_pose SOURCES test_floor_features_pose.cpp
  LIBRARIES slvnav_slv_models_core slvnav::testing)
slvnav_add_test(test_slv_models_pixel_measurement SOURCES test_pixel_measurement.cpp
  LIBRARIES slvnav_slv_models_core slvnav::testing)
slvnav_add_test(test_slv_models_relative_pose_clone SOURCES test_relative_pose_clone.cpp
  LIBRARIES slvnav_slv_models_core slvnav_filters_core slvnav::testing)
slvnav_add_benchmark(bench_slv_models SOURCES bench_slv_models.cpp
  LIBRARIES slvnav_slv_models_core slvnav_filters_core slvnav::testing)
