# The fault soak (issue 12 item 7): the injectors of plugins/fault_injection on hand-made streams (unit), and the
# soak itself: thousands of short faulty runs of the paper's flight through the engine (label `soak`; its run count
# is SLVNAV_SOAK_RUNS, see test_fault_soak.cpp and README "Reliability"). .ci/run leaves it out of the sanitizer
# suite (label soak), so it runs in the Release suite only.
slvnav_add_test(test_fault_injector SOURCES test_fault_injector.cpp LIBRARIES slvnav_fault_injection_core slvnav::testing)
slvnav_add_test(test_fault_soak SOURCES test_fault_soak.cpp LIBRARIES slvnav::engine LABELS slow soak ONE_PROCESS)
set_tests_properties(test_fault_soak PROPERTIES TIMEOUT 1800)
# The soak loads the plugin modules from the build's plugin folder.
foreach(module slvnav_fault_injection slvnav_paper_sim slvnav_cross_light slvnav_ins slvnav_filters slvnav_slv_models)
  if(TARGET ${module})
    add_dependencies(test_fault_soak ${module})
  endif()
endforeach()
