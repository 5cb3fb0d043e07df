# End-to-end: the paper's five-method comparison through the real plugins, and invalid variants of its config.
slvnav_add_test(test_paper_comparison SOURCES test_paper_comparison.cpp LIBRARIES slvnav::engine Boost::filesystem)
