# slvnav_slv_models: measurement models for the SLV channel (relative_pose_paper, relative_pose_clone,
# floor_pattern_pose). The sensor-derived R re-solves frames with the cross-light solver, so the core links
# slvnav_slv_geometry (sensor, forward model, solver) instead of copying it.
add_library(slvnav_slv_models_core STATIC
  src/relative_pose_paper.cpp
  src/relative_pose_clone.cpp
  src/floor_pattern_pose.cpp
  src/floor_features_pose.cpp
  src/pixel_measurement.cpp)
set_target_properties(slvnav_slv_models_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(slvnav_slv_models_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(slvnav_slv_models_core PUBLIC slvnav::sdk slvnav_slv_geometry)
slvnav_warnings(slvnav_slv_models_core)

slvnav_add_plugin(slvnav_slv_models SOURCES register.cpp LIBRARIES slvnav_slv_models_core)
slvnav_warnings(slvnav_slv_models)
