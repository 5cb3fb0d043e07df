slvnav_add_test(test_cross_light
  SOURCES test_test_vectors.cpp test_roundtrip.cpp test_noise_statistics.cpp test_nodes.cpp
  LIBRARIES slvnav_cross_light_core)
# The module's manifest, loaded from the build's plugin folder.
slvnav_add_test(test_cross_light_manifest
  SOURCES test_manifest.cpp
  LIBRARIES slvnav::sdk ${CMAKE_DL_LIBS})
add_dependencies(test_cross_light_manifest slvnav_cross_light)
slvnav_add_benchmark(bench_cross_light
  SOURCES bench_cross_light.cpp
  LIBRARIES slvnav_cross_light_core)
