# A sharded Monte Carlo through a local one-node Slurm (local_slurm_test.sh: munged, slurmctld and slurmd in a
# temporary folder, stopped again). Skipped (exit 77) where Slurm is not installed or the suite is not run as root,
# unless SLVNAV_REQUIRE_SLURM=1 (.ci/run), which makes that a failure.
add_test(NAME slurm.local_cluster_monte_carlo
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/local_slurm_test.sh $<TARGET_FILE:slvnav> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm.local_cluster_monte_carlo PROPERTIES LABELS "e2e;slow;slurm" SKIP_RETURN_CODE 77
                     TIMEOUT 300)
