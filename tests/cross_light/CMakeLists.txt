slvnav_add_test(test_cross_light
  SOURCES test_test_vectors.cpp test_roundtrip.cpp test_noise_statistics.cpp test_nodes.cpp
  LIBRARIES slvnav_cross_light_core)
slvnav_add_benchmark(bench_cross_light
  SOURCES bench_cross_light.cpp
  LIBRARIES slvnav_cross_light_core)
