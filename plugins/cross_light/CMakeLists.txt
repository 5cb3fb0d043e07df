# Structured-light measurement nodes: the simulator, the solver and the SLV-only chain in one static library
# (linked by the tests and benchmarks) on top of slvnav_slv_geometry (sensor, forward model, solver), plus the
# plugin module that registers the three node types.
add_library(slvnav_cross_light_core STATIC
  src/slv_chain.cpp
  src/simulator_node.cpp
  src/solver_node.cpp
  src/chain_node.cpp)
set_target_properties(slvnav_cross_light_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(slvnav_cross_light_core PUBLIC slvnav::sdk slvnav_slv_geometry)
target_include_directories(slvnav_cross_light_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
slvnav_warnings(slvnav_cross_light_core)

slvnav_add_plugin(slvnav_cross_light SOURCES register.cpp LIBRARIES slvnav_cross_light_core)
slvnav_warnings(slvnav_cross_light)
