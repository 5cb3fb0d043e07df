// imu_csv: a MeasurementSource without inputs that replays a recorded IMU log (EuRoC imu0/data.csv or a generic
// CSV with a column map) on its output port "imu". With format euroc, `path` may name an EuRoC folder (the
// sequence, its mav0 or its imu0 folder; euroc_layout.hpp), and the T_BS of the sensor.yaml beside EuRoC's data.csv
// is applied (sensor_yaml: auto).
//
// Lifecycle (engine thread of this node): configure() checks the parameters (sensor_to_body must be a rotation,
// the column map complete); start() takes the Reporter; generate() reads and parses the whole file and emits one
// ImuSample per accepted row, in strictly increasing time. Output frame: body. The file's rates and specific forces
// are in the sensor frame S; they are rotated by C_sb (sensor_to_body, v_b = C_sb v_s) and converted to rad/s and
// m/s^2. With a sensor.yaml, the file's S is first rotated into EuRoC's body B by its R_BS (v_B = R_BS v_s), and
// sensor_to_body then maps B to slvnav's body (its translation is not applied to an IMU: it would need the angular
// acceleration; EuRoC's imu0 T_BS is the identity). Timestamps are the file's own clock as int64 ns (EuRoC: Unix
// time); RunContext::t_end does not clip them. Steps longer than gap_warn_factor times the median step are counted
// and warned; one longer than max_gap_s fails the run (check_sampling_gaps(), csv_table.hpp).
#pragma once

#include <slvnav_csv_io/csv_table.hpp>
#include <slvnav_csv_io/reader_options.hpp>

#include <slvnav/plugin.hpp>
#include <slvnav/samples.hpp>

#include <string>
#include <vector>

namespace slvnav::csv_io {

/// `format`, in the order of kImuFormatChoices.
enum class ImuFormat { kEuroc, kGeneric };
inline constexpr const char* kImuFormatChoices = "euroc|generic";
inline constexpr const char* kGyroUnitChoices = "rad_s|deg_s";
inline constexpr const char* kAccelUnitChoices = "m_s2|g";
static_assert(choice_index(kImuFormatChoices, "generic") == static_cast<int>(ImuFormat::kGeneric));

// clang-format off
inline constexpr ParamSpec kImuCsvParams[] = {
  {"path", ParamType::kPath, "", nullptr, kNoMin, kNoMax, 0, nullptr,
   "IMU log to read, or (format euroc) an EuRoC sequence, mav0 or imu0 folder; relative to the YAML file's folder"},
  {"format", ParamType::kChoice, "", "euroc", kNoMin, kNoMax, 0, kImuFormatChoices,
   "euroc: '#timestamp [ns],w_x,w_y,w_z [rad/s],a_x,a_y,a_z [m/s^2]'; generic: columns/units below"},
  {"columns", ParamType::kString, "", "t=0,gx=1,gy=2,gz=3,ax=4,ay=5,az=6", kNoMin, kNoMax, 0, nullptr,
   "generic only: 0-based column of t, gx, gy, gz (rates, sensor frame), ax, ay, az (specific force)"},
  {"delimiter", ParamType::kChoice, "", "comma", kNoMin, kNoMax, 0, kDelimiterChoices,
   "generic only: field separator (whitespace = runs of spaces/tabs)"},
  {"time_unit", ParamType::kChoice, "", "ns", kNoMin, kNoMax, 0, kTimeUnitChoices,
   "generic only: unit of the timestamp column (parsed exactly as a decimal)"},
  {"gyro_unit", ParamType::kChoice, "", "rad_s", kNoMin, kNoMax, 0, kGyroUnitChoices,
   "generic only: unit of gx, gy, gz"},
  {"accel_unit", ParamType::kChoice, "", "m_s2", kNoMin, kNoMax, 0, kAccelUnitChoices,
   "generic only: unit of ax, ay, az (g = 9.80665 m/s^2)"},
  {"sensor_to_body", ParamType::kRealVector, "", "[1, 0, 0, 0, 1, 0, 0, 0, 1]", kNoMin, kNoMax, 9, nullptr,
   "row-major 3x3 DCM C_sb, v_b = C_sb v_s (rows: body axes in sensor coordinates)"},
  {"skip_header_lines", ParamType::kInt, "", "0", 0.0, 1.0e9, 0, nullptr,
   "lines ignored at the top of the file before '#' comments and data (for headers without '#')"},
  {"on_bad_row", ParamType::kChoice, "", "skip", kNoMin, kNoMax, 0, kBadRowChoices,
   "NaN/inf value, backwards or repeated timestamp: skip = drop, count and warn; error = fail the run"},
  {"sensor_yaml", ParamType::kChoice, "", "auto", kNoMin, kNoMax, 0, kSensorYamlChoices,
   "auto: rotate by R_BS of the sensor.yaml beside an EuRoC data.csv when there is one; ignore: do not read it"},
  {"gap_warn_factor", ParamType::kReal, "", "1.5", 1.0, 1.0e6, 0, nullptr,
   "a step longer than this multiple of the median step is a gap: counted (imu_gaps) and warned"},
  {"max_gap", ParamType::kReal, "s", "0.5", 0.0, 1.0e9, 0, nullptr,
   "a gap longer than this fails the run (the INS would integrate blind across it); 0 = no limit"},
};
// clang-format on

inline constexpr PortDecl kImuCsvOutputs[] = {{"imu", SampleKind::kImu}};

/// What configure() derived from the parameters.
struct ImuCsvConfig {
  std::string path;  ///< the data file (resolved from a folder when `path` named one)
  TableLayout layout;  ///< values: gx, gy, gz, ax, ay, az in the file's units, sensor frame
  double gyro_scale = 1.0;   ///< file unit -> rad/s
  double accel_scale = 1.0;  ///< file unit -> m/s^2
  Mat3 C_sb = Mat3::Identity();  ///< sensor_to_body, times R_BS when a sensor.yaml was applied
  std::string sensor_yaml;       ///< the sensor.yaml applied ("" = none)
  Vec3 t_BS = Vec3::Zero();      ///< its translation (m), reported, not applied
  GapPolicy gaps;
};

class ImuCsvSource : public MeasurementSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  /// Reads the file and emits every accepted row on port 0 ("imu").
  Status generate(Emitter& out) override;

  /// Reads the file into body-frame samples (what generate() emits); bad rows go to `reporter`. For tests and
  /// benchmarks; needs configure() first.
  Status read(Reporter& reporter, std::vector<ImuSample>& samples) const;
  const ImuCsvConfig& config() const { return config_; }

 private:
  ImuCsvConfig config_;
  bool configured_ = false;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::csv_io
