// mocap_csv: a MeasurementSource without inputs that replays a motion-capture / ground-truth pose file (EuRoC
// state_groundtruth_estimate0 or vicon0, OpenVINS vicon2gt, TUM, or a generic CSV with a column map) on its port
// "pose". With formats euroc_gt and vicon0, `path` may name an EuRoC folder (the sequence, mav0 or the sensor's
// folder; euroc_layout.hpp).
//
// Lifecycle as imu_csv (imu_csv.hpp). Frames (docs/math.md §0: C_xy maps x -> y): the file gives the pose of the
// sensor frame S in the world frame w (EuRoC's R): position p_w of S's origin, and a Hamilton quaternion q_RS
// whose rotation matrix is C_sw (S -> w), normalised on read. With sensor_to_body C_sb (v_b = C_sb v_s, the same
// matrix as imu_csv's) the emitted body attitude is C_bw = C_sw * C_bs, C_bs = C_sb^T; the body origin is S's
// origin (no lever arm); velocity stays in w; gyro/accel biases given in S are rotated into b
// (bias_b = C_sb bias_s). PoseSample::flags says which of velocity (kHasVelocity) and biases (kHasBias) the format
// carries.
//
// EuRoC extrinsics (sensor_yaml: auto, a sensor.yaml beside EuRoC's data.csv): the file's pose is of the sensor S
// (vicon0: the marker body); T_BS turns it into the pose of EuRoC's body B (the IMU) before sensor_to_body, which
// then maps B to slvnav's body: C_Bw = C_sw R_BS^T, p_w(B) = p_w(S) + C_sw t_SB with t_SB = -R_BS^T t_BS (the
// lever arm), biases in S rotated by R_BS. A translation with a velocity column is refused (the velocity would
// need the lever arm's rate).
//
// Time: time_offset_s is added to every timestamp of the file, exactly in integer ns (a known clock offset, or
// an injected one to test `slvnav time-offset`).
#pragma once

#include <slvnav_csv_io/csv_table.hpp>
#include <slvnav_csv_io/reader_options.hpp>

#include <slvnav/plugin.hpp>
#include <slvnav/samples.hpp>

#include <string>
#include <vector>

namespace slvnav::csv_io {

/// `format`, in the order of kMocapFormatChoices.
enum class MocapFormat { kEurocGt, kVicon0, kVicon2gt, kTum, kGeneric };
inline constexpr const char* kMocapFormatChoices = "euroc_gt|vicon0|vicon2gt|tum|generic";
static_assert(choice_index(kMocapFormatChoices, "vicon0") == static_cast<int>(MocapFormat::kVicon0));
static_assert(choice_index(kMocapFormatChoices, "vicon2gt") == static_cast<int>(MocapFormat::kVicon2gt));
static_assert(choice_index(kMocapFormatChoices, "tum") == static_cast<int>(MocapFormat::kTum));
static_assert(choice_index(kMocapFormatChoices, "generic") == static_cast<int>(MocapFormat::kGeneric));

// clang-format off
inline constexpr ParamSpec kMocapCsvParams[] = {
  {"path", ParamType::kPath, "", nullptr, kNoMin, kNoMax, 0, nullptr,
   "pose file to read, or (euroc_gt, vicon0) an EuRoC sequence, mav0 or sensor folder; relative to the YAML file"},
  {"format", ParamType::kChoice, "", nullptr, kNoMin, kNoMax, 0, kMocapFormatChoices,
   "euroc_gt: EuRoC state_groundtruth_estimate0/data.csv; vicon0: EuRoC vicon0/data.csv (t, p, q w-first); "
   "vicon2gt: OpenVINS '#time(ns),px,..,baz'; tum: 't[s] tx ty tz qx qy qz qw'; generic: columns below"},
  {"columns", ParamType::kString, "", "t=0,px=1,py=2,pz=3,qw=4,qx=5,qy=6,qz=7", kNoMin, kNoMax, 0, nullptr,
   "generic only: 0-based column of t, px..pz, qw..qz (required), vx..vz, bwx..bwz, bax..baz (optional groups)"},
  {"delimiter", ParamType::kChoice, "", "comma", kNoMin, kNoMax, 0, kDelimiterChoices,
   "generic only: field separator (whitespace = runs of spaces/tabs)"},
  {"time_unit", ParamType::kChoice, "", "ns", kNoMin, kNoMax, 0, kTimeUnitChoices,
   "generic only: unit of the timestamp column (parsed exactly as a decimal)"},
  {"sensor_to_body", ParamType::kRealVector, "", "[1, 0, 0, 0, 1, 0, 0, 0, 1]", kNoMin, kNoMax, 9, nullptr,
   "row-major 3x3 DCM C_sb, v_b = C_sb v_s, S = the frame whose pose the file gives"},
  {"skip_header_lines", ParamType::kInt, "", "0", 0.0, 1.0e9, 0, nullptr,
   "lines ignored at the top of the file before '#' comments and data (for headers without '#')"},
  {"on_bad_row", ParamType::kChoice, "", "skip", kNoMin, kNoMax, 0, kBadRowChoices,
   "NaN/inf value, backwards or repeated timestamp: skip = drop, count and warn; error = fail the run"},
  {"sensor_yaml", ParamType::kChoice, "", "auto", kNoMin, kNoMax, 0, kSensorYamlChoices,
   "auto: apply T_BS of the sensor.yaml beside an EuRoC data.csv when there is one (pose of S -> pose of B)"},
  {"time_offset", ParamType::kReal, "s", "0", -1.0e6, 1.0e6, 0, nullptr,
   "added to every timestamp of the file (s): a known clock offset, or an injected one"},
};
// clang-format on

inline constexpr PortDecl kMocapCsvOutputs[] = {{"pose", SampleKind::kPose}};

/// What configure() derived from the parameters.
struct MocapCsvConfig {
  std::string path;  ///< the data file (resolved from a folder when `path` named one)
  /// values: px, py, pz, qw, qx, qy, qz, then vx, vy, vz when has_velocity, then bwx, bwy, bwz, bax, bay, baz
  /// when has_bias (whatever the file's column order).
  TableLayout layout;
  bool has_velocity = false;
  bool has_bias = false;
  Mat3 C_sb = Mat3::Identity();  ///< sensor_to_body, times R_BS when a sensor.yaml was applied
  Vec3 t_SB = Vec3::Zero();      ///< EuRoC body origin in S coordinates (m) from sensor.yaml, else 0
  std::string sensor_yaml;       ///< the sensor.yaml applied ("" = none)
  Timestamp time_offset_ns = 0;  ///< added to every timestamp
};

class MocapCsvSource : public MeasurementSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  /// Reads the file and emits every accepted row on port 0 ("pose").
  Status generate(Emitter& out) override;

  /// Reads the file into body poses (what generate() emits); bad rows go to `reporter`. Needs configure().
  /// A quaternion of zero norm is an error naming the file and line.
  Status read(Reporter& reporter, std::vector<PoseSample>& poses) const;
  const MocapCsvConfig& config() const { return config_; }

 private:
  MocapCsvConfig config_;
  bool configured_ = false;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::csv_io
