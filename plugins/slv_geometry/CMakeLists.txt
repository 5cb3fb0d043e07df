# slvnav_slv_geometry: the cross-structured-light sensor without node classes, in one static PIC library: the
# sensor description and gates, the floor pattern and the forward model, the image-continuity tracker, the exposure
# clock, the pose solver and the ray/floor cut. No plugin of its own: cross_light (nodes), slv_models and
# cross_light_image link it, so none of them depends on another plugin's nodes. plugins/CMakeLists.txt always
# adds this folder, so that SLVNAV_ONLY_PLUGINS builds of any of the three still configure.
add_library(slvnav_slv_geometry STATIC
  src/sensor.cpp
  src/forward_model.cpp
  src/feature_track.cpp
  src/solver.cpp
  src/exposure_clock.cpp)
set_target_properties(slvnav_slv_geometry PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(slvnav_slv_geometry PUBLIC slvnav::sdk)
target_include_directories(slvnav_slv_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
slvnav_warnings(slvnav_slv_geometry)
