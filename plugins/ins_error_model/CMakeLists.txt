# ins_error_model: strapdown mechanization in an Earth-fixed ENU world frame and the paper's 18-state error model
# (eqs 20-30). The logic lives in the static library slvnav_ins_core (linked by tests and the plugin module).
add_library(slvnav_ins_core STATIC
  src/error_model.cpp
  src/mechanization.cpp
  src/transition_accumulator.cpp
  src/ins_propagator.cpp)
set_target_properties(slvnav_ins_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(slvnav_ins_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(slvnav_ins_core PUBLIC slvnav::sdk)
slvnav_warnings(slvnav_ins_core)

slvnav_add_plugin(slvnav_ins SOURCES register.cpp LIBRARIES slvnav_ins_core)
slvnav_warnings(slvnav_ins)
