# slvnav_pose_aiding: motion capture (or any pose source) as an aiding source: the pose_degrader scenario node and
# the absolute_pose measurement model. Logic in the static library slvnav_pose_aiding_core (linked directly by
# tests/pose_aiding); register.cpp only declares the plugin library.
add_library(slvnav_pose_aiding_core STATIC
  src/pose_degrader.cpp
  src/absolute_pose.cpp
  src/pose_gyro_bridge.cpp)
set_target_properties(slvnav_pose_aiding_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(slvnav_pose_aiding_core PUBLIC slvnav::sdk)
target_include_directories(slvnav_pose_aiding_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
slvnav_warnings(slvnav_pose_aiding_core)

slvnav_add_plugin(slvnav_pose_aiding SOURCES register.cpp LIBRARIES slvnav_pose_aiding_core)
slvnav_warnings(slvnav_pose_aiding)
