# Image pipeline of paper Section 5: a renderer of the downward camera's view and the line/cross detector, in one
# static library (linked by tests and benchmarks) on top of slvnav_slv_geometry, plus the plugin module.
# OpenCV (core, imgproc, imgcodecs) is linked into this library only.
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/SlvnavOpenCV.cmake)
add_library(slvnav_cross_light_image_core STATIC
  src/renderer.cpp
  src/detector.cpp
  src/renderer_node.cpp
  src/detector_node.cpp
  src/png_io.cpp
  src/image_folder.cpp
  src/cam_folder_writer.cpp
  src/figure10.cpp)
set_target_properties(slvnav_cross_light_image_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# slvnav_csv_io_core: image_folder reads its data.csv with csv_io's table reader and EuRoC folder rule (one piece
# of code); slvnav_output_folder: the renderer's write_folder is staged and swapped in like the engine's output.
target_link_libraries(slvnav_cross_light_image_core PUBLIC slvnav::sdk slvnav_slv_geometry slvnav_csv_io_core
  PRIVATE slvnav_opencv::core slvnav_opencv::imgproc slvnav_opencv::imgcodecs slvnav_output_folder)
target_include_directories(slvnav_cross_light_image_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
slvnav_warnings(slvnav_cross_light_image_core)

slvnav_add_plugin(slvnav_cross_light_image SOURCES register.cpp LIBRARIES slvnav_cross_light_image_core)
slvnav_warnings(slvnav_cross_light_image)
