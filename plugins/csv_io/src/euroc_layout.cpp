#include <slvnav_csv_io/csv_table.hpp>
#include <slvnav_csv_io/euroc_layout.hpp>
#include <slvnav_csv_io/reader_options.hpp>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <system_error>
#include <vector>

namespace slvnav::csv_io {
namespace {

namespace fs = std::filesystem;

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string number_text(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return buffer;
}

}  // namespace

Status locate_data_file(const std::string& path, const char* sensor, const std::string& key,
                        const std::string& no_folder_reason, DataLocation& out) {
  out = DataLocation{};
  std::error_code ec;
  if (!fs::is_directory(path, ec)) {
    // A file, or nothing at all: read_text_file() reports a missing file with the reason when the rows are read.
    out.data_file = path;
    // Only EuRoC's own name: a sensor.yaml beside some other file may describe another sensor of the folder.
    const fs::path beside = fs::path(path).parent_path() / "sensor.yaml";
    if (fs::path(path).filename() == "data.csv" && is_file(beside)) out.sensor_yaml = beside.string();
    return Status::ok();
  }
  if (sensor == nullptr) return Status::error(key + ": '" + path + "' is a folder; " + no_folder_reason);
  // The engine normalises paths lexically, which leaves "dir/." for "dir/": drop it so messages read cleanly.
  fs::path folder = fs::path(path);
  if (folder.filename() == ".") folder = folder.parent_path();
  const fs::path candidates[] = {folder / "data.csv", folder / sensor / "data.csv",
                                 folder / "mav0" / sensor / "data.csv"};
  for (const fs::path& c : candidates) {
    if (!is_file(c)) continue;
    out.data_file = c.string();
    out.from_folder = true;
    const fs::path yaml = c.parent_path() / "sensor.yaml";
    if (is_file(yaml)) out.sensor_yaml = yaml.string();
    return Status::ok();
  }
  return Status::error(key + ": folder '" + folder.string() + "' holds no " + sensor +
                       " data: looked for data.csv, " + sensor + "/data.csv and mav0/" + sensor +
                       "/data.csv in it (EuRoC's layout: <sequence>/mav0/" + sensor + "/data.csv)");
}

Status read_sensor_extrinsics(const std::string& yaml_path, SensorExtrinsics& out) {
  std::string text;
  if (Status s = read_text_file(yaml_path, text); !s) return s;
  // EuRoC's files start with OpenCV's "%YAML:1.0", which is not a YAML 1.2 directive: blank that line out (as a
  // comment, so that yaml-cpp's line numbers stay those of the file).
  if (text.rfind("%YAML:", 0) == 0) text[0] = '#';
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::error(yaml_path + ":" + std::to_string(e.mark.line + 1) + ": not readable as YAML: " + e.msg);
  }
  const std::string where = yaml_path + ": T_BS: ";
  if (!root.IsMap() || !root["T_BS"]) {
    return Status::error(yaml_path +
                         ": no T_BS (the sensor's extrinsics in EuRoC's layout); set sensor_yaml: ignore to read the "
                         "data without it");
  }
  const YAML::Node t_bs = root["T_BS"];
  std::vector<double> data;
  try {
    if (!t_bs.IsMap() || !t_bs["data"] || !t_bs["data"].IsSequence()) {
      return Status::error(where + "expected {rows: 4, cols: 4, data: [16 numbers]}");
    }
    if ((t_bs["rows"] && t_bs["rows"].as<int>() != 4) || (t_bs["cols"] && t_bs["cols"].as<int>() != 4)) {
      return Status::error(where + "expected a 4 x 4 matrix (rows: 4, cols: 4)");
    }
    for (const YAML::Node& v : t_bs["data"]) data.push_back(v.as<double>());
  } catch (const YAML::Exception& e) {
    return Status::error(yaml_path + ":" + std::to_string(e.mark.line + 1) + ": T_BS: " + e.msg);
  }
  if (data.size() != 16) {
    return Status::error(where + "expected 16 numbers (4 x 4, row-major), got " + std::to_string(data.size()));
  }
  for (double v : data) {
    if (!std::isfinite(v)) return Status::error(where + "contains a value that is not finite");
  }
  constexpr double kLastRowTolerance = 1e-9;  // written as 0.0 and 1.0 in every EuRoC file
  if (std::abs(data[12]) > kLastRowTolerance || std::abs(data[13]) > kLastRowTolerance ||
      std::abs(data[14]) > kLastRowTolerance || std::abs(data[15] - 1.0) > kLastRowTolerance) {
    return Status::error(where + "the last row is (" + number_text(data[12]) + ", " + number_text(data[13]) + ", " +
                         number_text(data[14]) + ", " + number_text(data[15]) +
                         "), not (0, 0, 0, 1): not a rigid transform");
  }
  const std::vector<double> rotation = {data[0], data[1], data[2], data[4], data[5],
                                        data[6], data[8], data[9], data[10]};
  if (Status s = rotation_from_row_major(rotation, yaml_path + ": T_BS rotation", out.R_BS); !s) return s;
  out.t_BS = Vec3(data[3], data[7], data[11]);
  return Status::ok();
}

}  // namespace slvnav::csv_io
