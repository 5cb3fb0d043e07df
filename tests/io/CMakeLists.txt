slvnav_add_test(test_csv_io
  SOURCES test_csv_table.cpp test_imu_csv.cpp test_mocap_csv.cpp test_euroc_real.cpp
  LIBRARIES slvnav_csv_io_core)
slvnav_add_benchmark(bench_csv_io SOURCES bench_csv_io.cpp LIBRARIES slvnav_csv_io_core)
