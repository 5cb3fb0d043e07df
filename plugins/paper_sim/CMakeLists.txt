# The paper's simulation sources: the truth flight and the IMU simulator. The logic lives in a static library
# (linked directly by tests/sim and its benchmark); register.cpp only declares the plugin library.
add_library(slvnav_paper_sim_core STATIC
  src/waypoint_curve.cpp
  src/paper_trajectory.cpp
  src/imu_simulator.cpp)
set_target_properties(slvnav_paper_sim_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(slvnav_paper_sim_core PUBLIC slvnav::sdk)
target_include_directories(slvnav_paper_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
slvnav_warnings(slvnav_paper_sim_core)

slvnav_add_plugin(slvnav_paper_sim SOURCES register.cpp LIBRARIES slvnav_paper_sim_core)
slvnav_warnings(slvnav_paper_sim)
