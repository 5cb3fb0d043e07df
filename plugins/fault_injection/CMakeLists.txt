# slvnav_fault_injection: faults as configuration (imu_faults, slv_faults scenario nodes) for the fault soak
# (tests/soak) and for anyone who wants to see a method ride out a bad sensor. Logic in the static library
# slvnav_fault_injection_core (linked directly by tests/soak's unit test); register.cpp only declares the library.
add_library(slvnav_fault_injection_core STATIC src/fault_injector.cpp)
set_target_properties(slvnav_fault_injection_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(slvnav_fault_injection_core PUBLIC slvnav::sdk)
target_include_directories(slvnav_fault_injection_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
slvnav_warnings(slvnav_fault_injection_core)

slvnav_add_plugin(slvnav_fault_injection SOURCES register.cpp LIBRARIES slvnav_fault_injection_core)
slvnav_warnings(slvnav_fault_injection)
