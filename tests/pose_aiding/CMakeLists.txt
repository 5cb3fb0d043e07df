# Motion capture as an aiding source (plugins/pose_aiding): the degrader's statistics and bookkeeping, the
# absolute_pose model's H against finite differences and its feedback sign through the real INS and filter, and
# end to end on a trimmed V1_01 (config/euroc, shipped): aided far below INS only, latency compensation, and the
# graph refusing to score a method against the samples it fuses without the explicit key.
slvnav_add_test(test_pose_degrader SOURCES test_pose_degrader.cpp LIBRARIES slvnav_pose_aiding_core slvnav::testing)
slvnav_add_test(test_absolute_pose SOURCES test_absolute_pose.cpp
  LIBRARIES slvnav_pose_aiding_core slvnav_ins_core slvnav_filters_core slvnav::testing)
slvnav_add_test(test_pose_gyro_bridge SOURCES test_pose_gyro_bridge.cpp LIBRARIES slvnav_pose_aiding_core slvnav::testing)
slvnav_add_test(test_mocap_aided SOURCES test_mocap_aided.cpp LIBRARIES slvnav::engine slvnav::testing LABELS e2e)
# The end-to-end test loads the plugin modules from the build's plugin folder.
foreach(module slvnav_pose_aiding slvnav_ins slvnav_filters slvnav_csv_io)
  if(TARGET ${module})
    add_dependencies(test_mocap_aided ${module})
  endif()
endforeach()
