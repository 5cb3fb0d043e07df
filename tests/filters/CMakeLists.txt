slvnav_add_test(test_filters_noise_estimator SOURCES test_noise_estimator.cpp LIBRARIES slvnav_filters_core)
slvnav_add_test(test_filters_error_state_filter SOURCES test_error_state_filter.cpp LIBRARIES slvnav_filters_core)
# The ins_error_model transitions drive the filter over a flight (absent in a partial build without that plugin).
if(TARGET slvnav_ins_core)
  slvnav_add_test(test_filters_predict_structure SOURCES test_predict_structure.cpp
                  LIBRARIES slvnav_filters_core slvnav_ins_core)
endif()
slvnav_add_test(test_filters_plugins SOURCES test_filter_plugins.cpp LIBRARIES slvnav_filters_core slvnav::testing)
slvnav_add_benchmark(bench_filters SOURCES bench_filters.cpp LIBRARIES slvnav_filters_core)
