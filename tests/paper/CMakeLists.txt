# End-to-end: the paper's five-method comparison through the real plugins, and invalid variants of its config.
# PaperComparison's cases share one run of the five methods (SetUpTestSuite): one ctest entry, so it runs once.
slvnav_add_test(test_paper_comparison SOURCES test_paper_comparison.cpp LIBRARIES slvnav::engine Boost::filesystem
                LABELS e2e slow SHARED_SETUP PaperComparison)
