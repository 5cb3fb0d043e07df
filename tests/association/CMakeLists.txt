# The data-association scenario matrix (issue 9): floor_pattern_pose in the three filters over start heights, grid
# spacings, pixel noise, IMU grades and structured-light outages, scored against the truth only here.
# Run alone with: ctest --test-dir build -L association
slvnav_add_test(test_association_matrix SOURCES test_association_matrix.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS association e2e slow)
