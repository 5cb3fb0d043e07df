# `slvnav evaluate` (ATE and RPE, engine/include/slvnav/engine/trajectory_metrics.hpp) through the program with the
# real csv_io reader: its flags, formats and refusals (test_evaluate_cli), and its numbers against an independent
# numpy implementation on a trajectory recorded on the real EuRoC V1_01 flight (metrics_numpy_crosscheck). The
# unit tests of the metrics are tests/engine/test_trajectory_metrics.cpp.
slvnav_add_test(test_evaluate_cli SOURCES test_evaluate_cli.cpp
                LIBRARIES nlohmann_json::nlohmann_json Boost::filesystem LABELS e2e)
target_compile_definitions(test_evaluate_cli PRIVATE SLVNAV_EXE="$<TARGET_FILE:slvnav>")
add_dependencies(test_evaluate_cli slvnav slvnav_csv_io)

# Debian's python3, which has numpy (a pyenv python3 earlier on PATH may not; tests/figures does the same).
find_program(SLVNAV_METRICS_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SLVNAV_METRICS_PYTHON)
  message(STATUS "tests/metrics: /usr/bin/python3 not found; metrics_numpy_crosscheck not added")
  return()
endif()
# The recorded estimate (data/README.md) against the shipped vicon2gt ground truth, whose sensor frame is turned
# into the estimate's body frame by v1_01_mocap_aided.yaml's imu_to_body.
add_test(NAME metrics_numpy_crosscheck
         COMMAND ${SLVNAV_METRICS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_trajectory_metrics.py
                 $<TARGET_FILE:slvnav> ${CMAKE_CURRENT_SOURCE_DIR}/data/v1_01_mocap_aided_2hz.tum
                 ${PROJECT_SOURCE_DIR}/config/euroc/V1_01_easy/groundtruth_vicon2gt.csv "0,0,1,0,-1,0,1,0,0"
                 ${CMAKE_CURRENT_BINARY_DIR}/crosscheck)
# check_trajectory_metrics.py exits 77 when numpy cannot be imported.
set_tests_properties(metrics_numpy_crosscheck PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "python;e2e")
