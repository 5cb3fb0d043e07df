#include <slvnav_csv_io/euroc_layout.hpp>
#include <slvnav_csv_io/imu_csv.hpp>
#include <slvnav_csv_io/reader_options.hpp>

#include <slvnav/earth_model.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace slvnav::csv_io {
namespace {

constexpr double kStandardGravity = earth::kStandardGravity;  // the engine's `g` unit uses the same value

// The EuRoC ASL layout (mav0/imu0/data.csv), names as in its header line.
TableLayout euroc_layout() {
  TableLayout l;
  l.delimiter = Delimiter::kComma;
  l.columns = 7;
  l.exact = true;
  l.time = {0, "timestamp"};
  l.time_exponent = 0;
  l.values = {{1, "w_RS_S_x"}, {2, "w_RS_S_y"}, {3, "w_RS_S_z"}, {4, "a_RS_S_x"}, {5, "a_RS_S_y"}, {6, "a_RS_S_z"}};
  return l;
}

double median_of(std::vector<double>& v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Units a file's magnitude suggests, from the value in the file's own units (what the file holds).
std::string accel_unit_guess(double file_value) {
  if (file_value > 0.5 && file_value < 1.5) return "the file looks like g (accel_unit: g)";
  if (file_value > 5.0 && file_value < 15.0) return "the file looks like m/s^2 (accel_unit: m_s2)";
  if (file_value > 500.0 && file_value < 1500.0) return "the file looks like mg (convert it to m/s^2 or g)";
  return "is it another unit, or not an accelerometer column?";
}

// The first second of the log (at least kMinRows rows): the median specific force and rate magnitudes should be
// gravity's (a vehicle at rest or in ordinary flight; kAccelRange) and those of a vehicle (below kMaxGyro, 2000
// deg/s). A file in g read as m/s^2 shows about 1, in mg about 1000; rates in deg/s read as rad/s exceed 35 at
// ordinary turn rates. Warned (counted as imu_units_implausible), not refused: a drop test or a centrifuge is real.
void check_units(const std::vector<ImuSample>& samples, const NumericTable& table, const ImuCsvConfig& c,
                 Reporter& reporter) {
  constexpr double kAccelRange[2] = {5.0, 15.0};  // m/s^2
  constexpr double kMaxGyro = 35.0;                // rad/s, 2000 deg/s
  constexpr std::size_t kMinRows = 10;             // fewer rows in the first second: too few to judge
  std::vector<double> accel, gyro;
  for (const ImuSample& s : samples) {
    if (s.t - samples.front().t > kNanosPerSecond) break;
    accel.push_back(s.accel.norm());
    gyro.push_back(s.gyro.norm());
  }
  if (accel.size() < kMinRows) return;
  const double a = median_of(accel), w = median_of(gyro);
  const std::string span = "over its first second (lines " + std::to_string(table.lines.front()) + "-" +
                           std::to_string(table.lines[accel.size() - 1]) + ")";
  char text[200];
  if (!(a >= kAccelRange[0] && a <= kAccelRange[1])) {
    std::snprintf(text, sizeof text, "the median specific force %s is %.4g m/s^2, not near gravity's 9.81 ",
                  span.c_str(), a);
    reporter.count("imu_units_implausible", 1);
    reporter.warn(c.path + ": " + text + "(read as " + (c.accel_scale == 1.0 ? "m/s^2" : "g") + "): " +
                  accel_unit_guess(a / c.accel_scale));
  }
  if (w > kMaxGyro) {
    std::snprintf(text, sizeof text, "the median angular rate %s is %.4g rad/s, above the 35 rad/s (2000 deg/s) ",
                  span.c_str(), w);
    reporter.count("imu_units_implausible", 1);
    reporter.warn(c.path + ": " + text + "of any vehicle (read as " + (c.gyro_scale == 1.0 ? "rad/s" : "deg/s") +
                  "): " + (c.gyro_scale == 1.0 ? "is the file in deg/s (gyro_unit: deg_s)?" : "is it another unit?"));
  }
}

}  // namespace

Status ImuCsvSource::configure(const Params& params) {
  ImuCsvConfig c;
  c.path = params.text("path");
  if (Status s = rotation_from_row_major(params.reals("sensor_to_body"), "sensor_to_body", c.C_sb); !s) return s;
  c.gaps.warn_factor = params.real("gap_warn_factor");
  c.gaps.max_gap_ns = static_cast<Timestamp>(std::llround(params.real("max_gap") * 1e9));
  c.gaps.max_key = "max_gap_s";

  DataLocation location;
  if (params.choice<ImuFormat>("format") == ImuFormat::kEuroc) {
    c.layout = euroc_layout();
    if (Status s = locate_data_file(c.path, "imu0", "path", "", location); !s) return s;
  } else {
    if (Status s = locate_data_file(c.path, nullptr, "path",
                                    "format generic needs a file (a folder is read with format euroc)", location);
        !s) {
      return s;
    }
    const std::vector<std::string> names = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
    std::map<std::string, int> map;
    if (Status s = parse_column_map(params.text("columns"), "columns", names, names, map); !s) return s;
    read_generic_format(params, c.layout);
    constexpr double kGyroScale[] = {1.0, kDegToRad};           // kGyroUnitChoices' order
    constexpr double kAccelScale[] = {1.0, kStandardGravity};   // kAccelUnitChoices' order
    c.gyro_scale = kGyroScale[params.choice<int>("gyro_unit")];
    c.accel_scale = kAccelScale[params.choice<int>("accel_unit")];
    generic_layout_columns(map, {"gx", "gy", "gz", "ax", "ay", "az"}, c.layout);
  }
  c.path = location.data_file;
  if (sensor_yaml_auto(params) && !location.sensor_yaml.empty()) {
    SensorExtrinsics extrinsics;
    if (Status s = read_sensor_extrinsics(location.sensor_yaml, extrinsics); !s) return s;
    c.C_sb = c.C_sb * extrinsics.R_BS;  // v_b = C_sb (R_BS v_s): S -> EuRoC's B -> slvnav's b
    c.sensor_yaml = location.sensor_yaml;
    c.t_BS = extrinsics.t_BS;
  }
  read_table_options(params, c.layout);
  config_ = std::move(c);
  configured_ = true;
  return Status::ok();
}

Status ImuCsvSource::start(const RunContext& context) {
  reporter_ = context.reporter;
  return Status::ok();
}

Status ImuCsvSource::read(Reporter& reporter, std::vector<ImuSample>& samples) const {
  samples.clear();
  if (!configured_) return Status::error("imu_csv: read() before configure()");
  NumericTable table;
  if (Status s = read_numeric_table(config_.path, config_.layout, reporter, table); !s) return s;
  // Rotating once per row with fixed-size Eigen: gyro_b = C_sb gyro_s, accel_b = C_sb accel_s.
  const Mat3 C_gyro = config_.gyro_scale * config_.C_sb;
  const Mat3 C_accel = config_.accel_scale * config_.C_sb;
  samples.resize(table.rows());
  // The table refuses NaN/inf in the file; a finite value near the double range's end (1e308) can still become
  // infinite through the unit scale or the rotation, which would reach the filters as inf. Such a row is a bad row
  // like one with a NaN (on_bad_row: skipped and counted, or an error), found before the gap check so that a
  // skipped row's step is judged as a gap.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < table.rows(); ++i) {
    const double* v = table.row(i);
    ImuSample& s = samples[kept];
    s.t = table.t[i];
    s.gyro = C_gyro * Vec3(v[0], v[1], v[2]);
    s.accel = C_accel * Vec3(v[3], v[4], v[5]);
    if (!s.gyro.allFinite() || !s.accel.allFinite()) {
      const int k = s.gyro.allFinite() ? 3 : 0;
      const std::vector<Column>& c = config_.layout.values;
      const std::string message = where(config_.path, table.lines[i]) +
                                  (k == 0 ? "angular rate (" : "specific force (") + c[k].name + ", " +
                                  c[k + 1].name + ", " + c[k + 2].name +
                                  ") overflows the double range after the unit conversion and sensor_to_body: no "
                                  "sensor reads that much";
      if (Status bad = bad_row(config_.layout.bad_rows, reporter, "rows_rejected_nonfinite", message); !bad)
        return bad;
      continue;
    }
    // The table keeps only the rows kept, so that the gap check and the unit check see the samples' rows.
    if (kept != i) {
      const std::size_t width = static_cast<std::size_t>(table.width);
      const std::size_t texts = static_cast<std::size_t>(table.text_width);
      table.t[kept] = table.t[i];
      table.lines[kept] = table.lines[i];
      std::copy(v, v + width, table.values.begin() + static_cast<std::ptrdiff_t>(kept * width));
      for (std::size_t k = 0; k < texts; ++k) table.texts[kept * texts + k] = std::move(table.texts[i * texts + k]);
    }
    ++kept;
  }
  samples.resize(kept);
  table.t.resize(kept);
  table.lines.resize(kept);
  table.values.resize(kept * static_cast<std::size_t>(table.width));
  table.texts.resize(kept * static_cast<std::size_t>(table.text_width));
  if (Status s = check_sampling_gaps(table, config_.path, config_.gaps, reporter); !s) return s;
  if (!config_.sensor_yaml.empty()) {
    reporter.count("sensor_yaml_applied", 1);
    if (config_.t_BS.norm() > 0.0) {
      char text[96];
      std::snprintf(text, sizeof(text), "(%.4g, %.4g, %.4g) m", config_.t_BS.x(), config_.t_BS.y(), config_.t_BS.z());
      reporter.warn(config_.sensor_yaml + ": T_BS translates the IMU by " + text +
                    " from the body origin; its readings are rotated only (no lever-arm correction)");
    }
  }
  check_units(samples, table, config_, reporter);
  return Status::ok();
}

Status ImuCsvSource::generate(Emitter& out) {
  if (reporter_ == nullptr) return Status::error("imu_csv: generate() before start() (no reporter)");
  std::vector<ImuSample> samples;
  if (Status s = read(*reporter_, samples); !s) return s;
  for (const ImuSample& s : samples) out.emit(0, s);
  return Status::ok();
}

}  // namespace slvnav::csv_io
