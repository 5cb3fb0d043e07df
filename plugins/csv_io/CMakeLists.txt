# slvnav_csv_io: the imu_csv and mocap_csv readers. Logic in the static library slvnav_csv_io_core (linked by the
# plugin module and by tests/io); register.cpp only declares the manifest.
add_library(slvnav_csv_io_core STATIC
  src/csv_table.cpp
  src/reader_options.cpp
  src/imu_csv.cpp
  src/mocap_csv.cpp
  src/euroc_layout.cpp)
target_include_directories(slvnav_csv_io_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# yaml-cpp reads EuRoC's sensor.yaml (T_BS) when a reader is pointed at an EuRoC folder.
target_link_libraries(slvnav_csv_io_core PUBLIC slvnav::sdk PRIVATE yaml-cpp::yaml-cpp)
set_target_properties(slvnav_csv_io_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
slvnav_warnings(slvnav_csv_io_core)

slvnav_add_plugin(slvnav_csv_io SOURCES register.cpp LIBRARIES slvnav_csv_io_core)
slvnav_warnings(slvnav_csv_io)
