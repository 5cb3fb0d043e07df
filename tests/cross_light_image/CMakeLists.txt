include(${PROJECT_SOURCE_DIR}/plugins/cross_light_image/cmake/SlvnavOpenCV.cmake)
# OpenCV imgcodecs only for the debug PNGs (SLVNAV_DEBUG_PNG=1 writes failing frames to /tmp).
slvnav_add_test(test_cross_light_image
  SOURCES test_accuracy.cpp test_pipeline.cpp test_nodes.cpp test_floor_defects.cpp
  LIBRARIES slvnav_cross_light_image_core slvnav_cross_light_core slvnav_opencv::imgcodecs slvnav::testing
            ${CMAKE_DL_LIBS}
  LABELS slow)  # rendered-image accuracy over many poses: 10-35 s per case, so not in the quick `-L unit` run
add_dependencies(test_cross_light_image slvnav_cross_light_image)
slvnav_add_benchmark(bench_cross_light_image
  SOURCES bench_cross_light_image.cpp
  LIBRARIES slvnav_cross_light_image_core)
# Images in and out (image_folder, write_folder, Figure 10): unit cases on the nodes and the replay identity run
# through the program.
slvnav_add_test(test_image_folder
  SOURCES test_image_folder.cpp
  LIBRARIES slvnav_cross_light_image_core slvnav_opencv::imgcodecs slvnav::testing
  LABELS unit)
target_compile_definitions(test_image_folder PRIVATE SLVNAV_EXE="$<TARGET_FILE:slvnav>"
                                                     SLVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The program and the plugin libraries config/paper/images.yaml uses (guarded: a partial SLVNAV_ONLY_PLUGINS build).
add_dependencies(test_image_folder slvnav)
foreach(plugin slvnav_cross_light_image slvnav_paper_sim slvnav_ins slvnav_filters slvnav_slv_models slvnav_cross_light)
  if(TARGET ${plugin})
    add_dependencies(test_image_folder ${plugin})
  endif()
endforeach()
# The renderer's defects (issue 16 item 3): each against its formula, the streams' independence, the parameters.
slvnav_add_test(test_cross_light_defects
  SOURCES test_defects.cpp
  LIBRARIES slvnav_cross_light_image_core slvnav::testing
  LABELS unit)
# The defect matrix (issue 16 item 6): each defect at three strengths through renderer, detector, solver and the
# floor-grid filter, in-process; prints the table (`ctest -L defect_matrix --verbose`), asserts the clean row.
slvnav_add_test(test_defect_matrix
  SOURCES defect_matrix.cpp
  LIBRARIES slvnav::engine slvnav_slv_geometry
  LABELS e2e slow defect_matrix
  ONE_PROCESS)
foreach(plugin slvnav_cross_light_image slvnav_paper_sim slvnav_ins slvnav_filters slvnav_slv_models slvnav_cross_light)
  if(TARGET ${plugin})
    add_dependencies(test_defect_matrix ${plugin})
  endif()
endforeach()
