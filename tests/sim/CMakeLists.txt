# Tests and benchmark of the simulation sources in plugins/paper_sim.
slvnav_add_test(test_paper_trajectory SOURCES test_paper_trajectory.cpp
                LIBRARIES slvnav_paper_sim_core slvnav::testing)
slvnav_add_test(test_imu_simulator SOURCES test_imu_simulator.cpp
                LIBRARIES slvnav_paper_sim_core slvnav::testing)
slvnav_add_benchmark(bench_paper_sim SOURCES bench_paper_sim.cpp
                     LIBRARIES slvnav_paper_sim_core slvnav::testing)
slvnav_add_test(test_paper_sim_manifest SOURCES test_paper_sim_manifest.cpp LIBRARIES slvnav::sdk slvnav::testing ${CMAKE_DL_LIBS})
add_dependencies(test_paper_sim_manifest slvnav_paper_sim)
