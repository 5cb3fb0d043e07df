# The shipped configurations' outputs against checked-in digests (digests/<case>.txt): any change of an output byte
# fails here, and the commit that changes numbers regenerates the digests and says why:
#   cmake --build build --target update_output_digests
slvnav_add_test(test_output_digests SOURCES test_output_digests.cpp LIBRARIES Boost::filesystem LABELS unit outputs)
target_compile_definitions(test_output_digests PRIVATE SLVNAV_EXE="$<TARGET_FILE:slvnav>")
# Every plugin library of this build: the shipped configurations use them all between them.
add_dependencies(test_output_digests slvnav)
if(TARGET slvnav_plugin_index)
  add_dependencies(test_output_digests slvnav_plugin_index)  # the runs load only what they use, as a user's do
endif()
foreach(plugin slvnav_paper_sim slvnav_ins slvnav_filters slvnav_slv_models slvnav_cross_light slvnav_pose_aiding
               slvnav_csv_io slvnav_cross_light_image)
  if(TARGET ${plugin})
    add_dependencies(test_output_digests ${plugin})
  endif()
endforeach()
add_custom_target(update_output_digests
  COMMAND ${CMAKE_COMMAND} -E env SLVNAV_UPDATE_DIGESTS=1 $<TARGET_FILE:test_output_digests>
  DEPENDS test_output_digests
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
  COMMENT "Regenerating tests/outputs/digests/*.txt from this build's outputs"
  USES_TERMINAL)

# Every summary.json of the shipped configurations (cropped to 20 s), of the optional-block variants and of
# `slvnav evaluate` against docs/summary.schema.json (check_summary_schema.py; Debian's python3-jsonschema).
find_program(SLVNAV_SCHEMA_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SLVNAV_SCHEMA_PYTHON)
  add_test(NAME summary_schema
           COMMAND ${SLVNAV_SCHEMA_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_summary_schema.py $<TARGET_FILE:slvnav>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/summary_schema)
  set_tests_properties(summary_schema PROPERTIES TIMEOUT 600 LABELS "python;e2e")
endif()
