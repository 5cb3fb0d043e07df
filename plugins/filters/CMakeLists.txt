# slvnav_filters: kalman_filter, sage_husa_filter, adaptive_sage_husa_filter (one shared implementation).
add_library(slvnav_filters_core STATIC
  src/noise_estimator.cpp
  src/error_state_filter.cpp
  src/filter_plugins.cpp)
set_target_properties(slvnav_filters_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(slvnav_filters_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(slvnav_filters_core PUBLIC slvnav::sdk PRIVATE Boost::headers)
slvnav_warnings(slvnav_filters_core)

slvnav_add_plugin(slvnav_filters SOURCES register.cpp LIBRARIES slvnav_filters_core)
slvnav_warnings(slvnav_filters)
