// The EuRoC ASL folder layout, for readers whose `path` may name a folder instead of a file.
//
// A raw EuRoC sequence is <sequence>/mav0/<sensor>/{data.csv, sensor.yaml}, with <sensor> one of imu0,
// state_groundtruth_estimate0, vicon0 (and cam0, leica0 ... that these readers do not read). Pointing a
// configuration at another sequence should be a change of one folder name, so imu_csv and mocap_csv accept the
// sequence folder, its mav0 folder or the sensor's own folder, and pick the sensor's file by their format.
//
// Who calls what: ImuCsvSource::configure() and MocapCsvSource::configure() call locate_data_file() with the
// sensor folder their format reads, then read_sensor_extrinsics() on the sensor.yaml beside the data.csv when
// there is one and `sensor_yaml: auto`. Both run once per node, before any data is read, so a wrong folder is a
// configuration error naming the YAML key.
//
// Frames: EuRoC's T_BS maps sensor coordinates to EuRoC's body frame B (the IMU's frame on the EuRoC MAV):
// p_B = R_BS p_S + t_BS. In slvnav's notation R_BS is C_SB (S -> B) and t_BS is the sensor origin in B, metres.
#pragma once

#include <slvnav/nav_math.hpp>
#include <slvnav/status.hpp>

#include <string>

namespace slvnav::csv_io {

/// Where a reader's rows live.
struct DataLocation {
  std::string data_file;    ///< the file to read (the path as given when it names a file)
  /// "<folder of data_file>/sensor.yaml" when the data file is EuRoC's data.csv and that file exists, else "".
  std::string sensor_yaml;
  bool from_folder = false;  ///< `path` named a folder
};

/// `path` names a file: that file. A folder D: the first that exists of D/data.csv (D is the sensor's folder),
/// D/<sensor>/data.csv (D is mav0), D/mav0/<sensor>/data.csv (D is the sequence). Error, naming `key`, the folder
/// and every place looked at, when none exists. `sensor` may be nullptr: then a folder is refused with
/// `no_folder_reason` (the format has no EuRoC folder, e.g. TUM).
Status locate_data_file(const std::string& path, const char* sensor, const std::string& key,
                        const std::string& no_folder_reason, DataLocation& out);

/// T_BS of an EuRoC sensor.yaml: R_BS (S -> B) and t_BS (m, in B).
struct SensorExtrinsics {
  Mat3 R_BS = Mat3::Identity();
  Vec3 t_BS = Vec3::Zero();
};

/// Reads `T_BS: {rows: 4, cols: 4, data: [16 numbers, row-major]}` from an EuRoC sensor.yaml. The OpenCV
/// directive line "%YAML:1.0" that EuRoC's files start with is accepted. The rotation block must be a rotation
/// (within 1e-4, as sensor_to_body; the nearest exact rotation is used) and the last row 0, 0, 0, 1. Errors name
/// the file and, for YAML syntax, its line: "<file>:3: ...", "<file>: T_BS: expected 16 numbers, got 12".
Status read_sensor_extrinsics(const std::string& yaml_path, SensorExtrinsics& out);

}  // namespace slvnav::csv_io
