# End-to-end on the real flight (config/euroc/v1_01_compare.yaml, the shipped V1_01 data, real plugins), trimmed.
slvnav_add_test(test_real_flight SOURCES test_real_flight.cpp LIBRARIES slvnav::engine LABELS e2e slow ONE_PROCESS)
