# Filter consistency of the SLV measurement models, end to end through the engine and the real plugins.
slvnav_add_test(test_consistency SOURCES test_consistency.cpp LIBRARIES slvnav::engine slvnav_filters_core slvnav_slv_models_core
                LABELS consistency e2e slow ONE_PROCESS)
add_dependencies(test_consistency slvnav_slv_models slvnav_filters slvnav_cross_light slvnav_paper_sim slvnav_ins)
