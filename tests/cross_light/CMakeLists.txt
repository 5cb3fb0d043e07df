# test_nodes drives the simulator over the paper's flight too (plugins/paper_sim's truth, linked directly).
slvnav_add_test(test_cross_light
  SOURCES test_test_vectors.cpp test_roundtrip.cpp test_noise_statistics.cpp test_nodes.cpp test_feature_track.cpp
  LIBRARIES slvnav_cross_light_core slvnav_paper_sim_core slvnav::testing)
# The module's manifest, loaded from the build's plugin folder.
slvnav_add_test(test_cross_light_manifest
  SOURCES test_manifest.cpp
  LIBRARIES slvnav::sdk slvnav::testing ${CMAKE_DL_LIBS})
add_dependencies(test_cross_light_manifest slvnav_cross_light)
slvnav_add_benchmark(bench_cross_light
  SOURCES bench_cross_light.cpp
  LIBRARIES slvnav_slv_geometry)
