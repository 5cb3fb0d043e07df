// The slvnav_csv_io plugin library: real-log readers. The logic lives in slvnav_csv_io_core (src/).
#include <slvnav_csv_io/imu_csv.hpp>
#include <slvnav_csv_io/mocap_csv.hpp>

#include <slvnav/register.hpp>

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_csv_io", "0.1.0",
    slvnav::make_entry<slvnav::csv_io::ImuCsvSource>("imu_csv",
                                                     "IMU log reader: EuRoC imu0 CSV or a generic CSV column map")
        .with_params(slvnav::csv_io::kImuCsvParams)
        .with_outputs(slvnav::csv_io::kImuCsvOutputs),
    slvnav::make_entry<slvnav::csv_io::MocapCsvSource>(
        "mocap_csv", "pose file reader: EuRoC ground truth, vicon2gt, TUM, or a generic CSV column map")
        .with_params(slvnav::csv_io::kMocapCsvParams)
        .with_outputs(slvnav::csv_io::kMocapCsvOutputs))
