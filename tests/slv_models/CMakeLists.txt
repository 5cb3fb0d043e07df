slvnav_add_test(test_slv_models_relative_pose_paper SOURCES test_relative_pose_paper.cpp
  LIBRARIES slvnav_slv_models_core)
# Shared test helper (builds Params from a ParamSpec's defaults) lives with the filter tests.
target_include_directories(test_slv_models_relative_pose_paper PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../filters/support)
