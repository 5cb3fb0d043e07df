slvnav_add_test(test_csv_io
  SOURCES test_csv_table.cpp test_imu_csv.cpp test_mocap_csv.cpp test_euroc_real.cpp test_manifest.cpp
          test_euroc_folder.cpp test_bad_input.cpp test_input_limits.cpp
  LIBRARIES slvnav_csv_io_core slvnav::testing ${CMAKE_DL_LIBS})
# test_manifest.cpp loads the built module the way the engine will (dlopen + the extern "C" manifest).
add_dependencies(test_csv_io slvnav_csv_io)
target_compile_definitions(test_csv_io PRIVATE SLVNAV_CSV_IO_MODULE="$<TARGET_FILE:slvnav_csv_io>")

slvnav_add_benchmark(bench_csv_io SOURCES bench_csv_io.cpp LIBRARIES slvnav_csv_io_core slvnav::testing)
