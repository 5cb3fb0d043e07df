include(${PROJECT_SOURCE_DIR}/plugins/cross_light_image/cmake/SlvnavOpenCV.cmake)
slvnav_add_test(test_cross_light_image
  SOURCES test_accuracy.cpp
  LIBRARIES slvnav_cross_light_image_core slvnav_opencv::imgcodecs)
slvnav_add_benchmark(bench_cross_light_image
  SOURCES bench_cross_light_image.cpp
  LIBRARIES slvnav_cross_light_image_core)
