#include <slvnav_csv_io/euroc_layout.hpp>
#include <slvnav_csv_io/mocap_csv.hpp>
#include <slvnav_csv_io/reader_options.hpp>

#include <cmath>
#include <limits>
#include <map>

namespace slvnav::csv_io {
namespace {

// EuRoC's state_groundtruth_estimate0 and OpenVINS' vicon2gt files share one 17-column order:
// t, p(3), q(w, x, y, z), v(3), b_w(3), b_a(3); they differ in their header names only.
TableLayout seventeen_column_layout(const char* const (&names)[17]) {
  TableLayout l;
  l.delimiter = Delimiter::kComma;
  l.columns = 17;
  l.exact = true;
  l.time = {0, names[0]};
  l.time_exponent = 0;
  for (int i = 1; i < 17; ++i) l.values.push_back({i, names[i]});
  return l;
}

constexpr const char* kEurocGtNames[17] = {
    "timestamp",  "p_RS_R_x",   "p_RS_R_y",   "p_RS_R_z",   "q_RS_w",     "q_RS_x",
    "q_RS_y",     "q_RS_z",     "v_RS_R_x",   "v_RS_R_y",   "v_RS_R_z",   "b_w_RS_S_x",
    "b_w_RS_S_y", "b_w_RS_S_z", "b_a_RS_S_x", "b_a_RS_S_y", "b_a_RS_S_z"};
constexpr const char* kVicon2gtNames[17] = {"time(ns)", "px",  "py",  "pz",  "qw",  "qx",  "qy",  "qz", "vx",
                                            "vy",       "vz",  "bwx", "bwy", "bwz", "bax", "bay", "baz"};

// EuRoC's vicon0/data.csv: t, p(3), q(w, x, y, z); names as in its header line.
TableLayout vicon0_layout() {
  TableLayout l;
  l.delimiter = Delimiter::kComma;
  l.columns = 8;
  l.exact = true;
  l.time = {0, "timestamp"};
  l.time_exponent = 0;
  l.values = {{1, "p_RS_R_x"}, {2, "p_RS_R_y"}, {3, "p_RS_R_z"}, {4, "q_RS_w"},
              {5, "q_RS_x"},   {6, "q_RS_y"},   {7, "q_RS_z"}};
  return l;
}

// TUM: "t tx ty tz qx qy qz qw", seconds, whitespace separated; stored in the canonical order p, q(w, x, y, z).
TableLayout tum_layout() {
  TableLayout l;
  l.delimiter = Delimiter::kWhitespace;
  l.columns = 8;
  l.exact = true;
  l.time = {0, "t"};
  l.time_exponent = 9;
  l.values = {{1, "tx"}, {2, "ty"}, {3, "tz"}, {7, "qw"}, {4, "qx"}, {5, "qy"}, {6, "qz"}};
  return l;
}

}  // namespace

Status MocapCsvSource::configure(const Params& params) {
  MocapCsvConfig c;
  c.path = params.text("path");
  if (Status s = rotation_from_row_major(params.reals("sensor_to_body"), "sensor_to_body", c.C_sb); !s) return s;
  c.time_offset_ns = static_cast<Timestamp>(std::llround(params.real("time_offset") * 1e9));
  const MocapFormat format = params.choice<MocapFormat>("format");
  const std::string& format_word = params.text("format");

  // A folder is read for the formats that EuRoC's mav0 layout holds; the others need their file.
  const char* sensor = format == MocapFormat::kEurocGt ? "state_groundtruth_estimate0"
                       : format == MocapFormat::kVicon0 ? "vicon0"
                                                         : nullptr;
  DataLocation location;
  if (Status s = locate_data_file(c.path, sensor, "path",
                                  "format " + format_word +
                                      " needs a file (a folder is read with formats euroc_gt and vicon0, EuRoC's "
                                      "mav0 layout)",
                                  location);
      !s) {
    return s;
  }
  if (format == MocapFormat::kEurocGt || format == MocapFormat::kVicon2gt) {
    c.layout = seventeen_column_layout(format == MocapFormat::kEurocGt ? kEurocGtNames : kVicon2gtNames);
    c.has_velocity = true;
    c.has_bias = true;
  } else if (format == MocapFormat::kVicon0) {
    c.layout = vicon0_layout();
  } else if (format == MocapFormat::kTum) {
    c.layout = tum_layout();
  } else {
    const std::vector<std::string> required = {"t", "px", "py", "pz", "qw", "qx", "qy", "qz"};
    const std::vector<std::string> velocity = {"vx", "vy", "vz"};
    const std::vector<std::string> bias = {"bwx", "bwy", "bwz", "bax", "bay", "baz"};
    std::vector<std::string> allowed = required;
    allowed.insert(allowed.end(), velocity.begin(), velocity.end());
    allowed.insert(allowed.end(), bias.begin(), bias.end());
    std::map<std::string, int> map;
    if (Status s = parse_column_map(params.text("columns"), "columns", allowed, required, map); !s) return s;
    // An optional group is all or nothing: a partial velocity or bias would be emitted as valid with zeros.
    auto group = [&](const std::vector<std::string>& names, const char* what, bool& present) -> Status {
      std::size_t n = 0;
      for (const std::string& name : names) n += map.count(name);
      if (n != 0 && n != names.size()) {
        std::string list;
        for (const std::string& name : names) list += (list.empty() ? "" : ", ") + name;
        return Status::error(std::string("columns: ") + what + " needs all of " + list + " or none");
      }
      present = n == names.size();
      return Status::ok();
    };
    if (Status s = group(velocity, "velocity", c.has_velocity); !s) return s;
    if (Status s = group(bias, "bias", c.has_bias); !s) return s;
    read_generic_format(params, c.layout);
    std::vector<std::string> order = {"px", "py", "pz", "qw", "qx", "qy", "qz"};
    if (c.has_velocity) order.insert(order.end(), velocity.begin(), velocity.end());
    if (c.has_bias) order.insert(order.end(), bias.begin(), bias.end());
    generic_layout_columns(map, order, c.layout);
  }
  c.path = location.data_file;
  if (sensor_yaml_auto(params) && !location.sensor_yaml.empty()) {
    SensorExtrinsics extrinsics;
    if (Status s = read_sensor_extrinsics(location.sensor_yaml, extrinsics); !s) return s;
    if (c.has_velocity && extrinsics.t_BS.norm() > 0.0) {
      return Status::error(location.sensor_yaml +
                           ": T_BS has a translation, and the velocity column would need the lever arm's rate, "
                           "which this reader does not apply; set sensor_yaml: ignore (and give the rotation in "
                           "sensor_to_body) to read the file as it is");
    }
    c.C_sb = c.C_sb * extrinsics.R_BS;  // v_b = C_sb (R_BS v_s): S -> EuRoC's B -> slvnav's b
    c.t_SB = -(extrinsics.R_BS.transpose() * extrinsics.t_BS);
    c.sensor_yaml = location.sensor_yaml;
  }
  read_table_options(params, c.layout);
  config_ = std::move(c);
  configured_ = true;
  return Status::ok();
}

Status MocapCsvSource::start(const RunContext& context) {
  reporter_ = context.reporter;
  return Status::ok();
}

Status MocapCsvSource::read(Reporter& reporter, std::vector<PoseSample>& poses) const {
  poses.clear();
  if (!configured_) return Status::error("mocap_csv: read() before configure()");
  NumericTable table;
  if (Status s = read_numeric_table(config_.path, config_.layout, reporter, table); !s) return s;
  if (!config_.sensor_yaml.empty()) reporter.count("sensor_yaml_applied", 1);
  poses.resize(table.rows());
  const Mat3 C_bs = config_.C_sb.transpose();
  std::uint32_t flags = 0;
  if (config_.has_velocity) flags |= PoseSample::kHasVelocity;
  if (config_.has_bias) flags |= PoseSample::kHasBias;
  const int v0 = 7;                                // first velocity value
  const int b0 = config_.has_velocity ? 10 : 7;  // first bias value
  for (std::size_t i = 0; i < table.rows(); ++i) {
    const double* v = table.row(i);
    Eigen::Quaterniond q_RS(v[3], v[4], v[5], v[6]);  // Hamilton (w, x, y, z): rotation matrix = C_sw
    double norm = q_RS.norm();
    if (std::isinf(norm)) {
      // Squares of components near 1e154 or above overflow; scaled by the largest component, the quaternion
      // still gives its rotation (otherwise dividing by inf would turn it into zeros).
      q_RS.coeffs() /= q_RS.coeffs().cwiseAbs().maxCoeff();
      norm = q_RS.norm();
    }
    if (!(norm > 1e-9)) {
      return Status::error(where(config_.path, table.lines[i]) + "quaternion (" + config_.layout.values[3].name +
                           ", " + config_.layout.values[4].name + ", " + config_.layout.values[5].name + ", " +
                           config_.layout.values[6].name + ") has zero norm");
    }
    q_RS.coeffs() /= norm;
    PoseSample& pose = poses[i];
    pose.t = table.t[i];
    if (config_.time_offset_ns != 0) {
      Timestamp shifted = 0;
      if (__builtin_add_overflow(pose.t, config_.time_offset_ns, &shifted)) {
        return Status::error(where(config_.path, table.lines[i]) + "timestamp " + std::to_string(pose.t) +
                             " ns plus time_offset_s leaves the int64 nanosecond range");
      }
      pose.t = shifted;
    }
    const Mat3 C_sw = q_RS.toRotationMatrix();
    pose.C_bw = C_sw * C_bs;  // C_bw = C_sw C_bs
    pose.p_w = Vec3(v[0], v[1], v[2]) + C_sw * config_.t_SB;  // t_SB = 0 unless a sensor.yaml moved the origin
    if (config_.has_velocity) pose.v_w = Vec3(v[v0], v[v0 + 1], v[v0 + 2]);
    if (config_.has_bias) {
      pose.bias_gyro = config_.C_sb * Vec3(v[b0], v[b0 + 1], v[b0 + 2]);
      pose.bias_accel = config_.C_sb * Vec3(v[b0 + 3], v[b0 + 4], v[b0 + 5]);
    }
    pose.flags = flags;
    // The table refuses NaN/inf in the file; a finite position or bias near the double range's end can still
    // become infinite through the sensor.yaml offset or rotation.
    if (!pose.p_w.allFinite() || !pose.v_w.allFinite() || !pose.bias_gyro.allFinite() ||
        !pose.bias_accel.allFinite()) {
      return Status::error(where(config_.path, table.lines[i]) +
                           "position, velocity or bias overflows the double range after the sensor.yaml "
                           "transform: no motion-capture system reads that much");
    }
  }
  return Status::ok();
}

Status MocapCsvSource::generate(Emitter& out) {
  if (reporter_ == nullptr) return Status::error("mocap_csv: generate() before start() (no reporter)");
  std::vector<PoseSample> poses;
  if (Status s = read(*reporter_, poses); !s) return s;
  for (const PoseSample& pose : poses) out.emit(0, pose);
  return Status::ok();
}

}  // namespace slvnav::csv_io
