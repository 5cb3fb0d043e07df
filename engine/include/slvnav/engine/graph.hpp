// slvnav engine: the validated run description built from a YAML graph.
//
// File layout (all keys are checked; values carry units in their key names and are converted to SI here):
//   schema_version: 1
//   definitions: {...}            # free-form; a place for YAML anchors shared below
//   seed: 42                      # base seed, 0 .. 2^64-1; every node derives its own stream from it and its name
//   duration_s: 300               # optional crop of all streams (from the earliest sample)
//   plugin_paths: [dir, ...]      # optional extra plugin folders or files, relative to this file
//   include: other.yaml           # optional; its keys are merged under this file's
//   output: {rate_hz: 10, frame: body}
//                                 # trajectory/error output rate (0 = every IMU sample); the frame whose pose the
//                                 # trajectory files hold: body, or a node's sensor frame (RunPlan::output_frame)
//   limits: {max_samples: 10000000, min_reference_coverage: 0.5, imu_gap_factor: 5, imu_gaps: warn}
//                                 # optional (README "Reliability"): samples all scenario streams may hold together;
//                                 # share of a method's estimates that must fall inside the reference's span to be
//                                 # scored; IMU steps above this multiple of the median step: warn|refuse
//   metrics: {alignment: [none, posyaw, se3], align_first_poses: 0, align_first_s: 0,
//             rpe_lengths_m: [..], rpe_length_fractions: [0.1, 0.2, 0.3, 0.4, 0.5]}
//                                 # optional (trajectory_metrics.hpp): ATE for each alignment (the first is the
//                                 # headline), the alignment window (0 = all), RPE lengths (default: the fractions
//                                 # of the reference path)
//   scenario:                     # nodes that produce data, linked by name
//     <node>: {type: <source type>, params: {...}, inputs: {<port>: <node>[.<port>]}}
//   reference: <channel>          # pose channel that estimates are scored against
//   methods:
//     <method>:
//       inherits: <other method>  # optional: deep-merge the other method's keys, then override
//       label: <text>             # optional display name for figures and summary.json (not inherited)
//       pose_channel: <channel>   # EITHER score a pose channel of the scenario as this method's estimate
//       propagator: {type: ..., params: {...}}   # OR run a propagator on an IMU channel,
//       imu: <channel>
//       initial_state: {from: <pose channel>, attitude_error_deg: [3], velocity_error_m_s: [3],
//                       position_error_m: [3], bias: zero|reference|rest}
//                      # or an explicit state: {attitude_deg: [roll, pitch, yaw], velocity_m_s: [3],
//                      #                       position_m: [3], plus the *_error keys}
//                      # From a rest segment at the start of the IMU stream (rest_init.hpp), with either:
//                      #   bias: rest (gyro and accelerometer biases), roll_pitch: pose|rest (levelling; the
//                      #   heading stays the pose's), imu_noise: propagator|rest (white-noise densities), and
//                      #   rest: {window_s: 0.25, gyro_threshold_deg_s: 2, accel_threshold_m_s2: 0.2,
//                      #          min_duration_s: 1, max_duration_s: 0, noise_inflation: 1,
//                      #          gravity: propagator|rest}
//       filter: {type: ..., params: {...}}       # optional: a filter fed by the aiding channels
//       time_update_interval_s: 0.1
//       score_against_aiding_source: false   # true allows scoring against the samples it fuses (fuses_reference)
//       aiding:
//         - {channel: <channel>, model: {type: ..., params: {...}}, latency_s: 0,
//            outages_s: [start, end, ...]}   # optional: pairs of times (s from the run's start) not fused
// A channel is `<node>` (when the node has one output) or `<node>.<port>`.
#pragma once

#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/plugin_registry.hpp>
#include <slvnav/engine/rest_init.hpp>
#include <slvnav/engine/trajectory_metrics.hpp>
#include <slvnav/nav_math.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace slvnav::engine {

/// An output port of a scenario node.
struct ChannelRef {
  int node = -1;
  int port = -1;
  bool valid() const { return node >= 0; }
};

struct ScenarioNode {
  std::string name;
  const PluginType* type = nullptr;
  Params params;
  Mark mark;  ///< where the node is written, for errors its plugin reports from configure()
  std::vector<ChannelRef> inputs;  ///< one per declared input port
  std::uint64_t seed = 0;
};

struct AidingSpec {
  std::string channel_name;
  ChannelRef channel;
  Mark channel_mark;  ///< where `channel:` is written, for the graph's errors about it
  const PluginType* model = nullptr;
  Params model_params;
  Mark model_mark;
  double latency_s = 0.0;
  /// Simulated outages: pairs [start, end) in seconds from the start of the run; epochs inside are not fused.
  std::vector<std::pair<double, double>> outages_s;
};

struct InitialStateSpec {
  ChannelRef from;                     ///< pose channel the initial state is read from (unless explicit_state)
  bool explicit_state = false;         ///< the state is written in the YAML (attitude_deg, velocity_m_s, position_m)
  Mat3 C_bw = Mat3::Identity();
  Vec3 v_w = Vec3::Zero();
  Vec3 p_w = Vec3::Zero();
  Vec3 attitude_error = Vec3::Zero();  ///< rad, phi convention: C_bw_est = Exp(phi) C_bw_true
  Vec3 velocity_error = Vec3::Zero();  ///< m/s, v_est = v_true + dv
  Vec3 position_error = Vec3::Zero();  ///< m, p_est = p_true + dP
  bool bias_from_reference = false;
  /// bias: given: the biases written in the YAML (gyro_bias_rad_s, accel_bias_m_s2; body frame, NavState
  /// conventions: the propagator subtracts them from the IMU's readings).
  bool bias_given = false;
  Vec3 gyro_bias = Vec3::Zero();   ///< rad/s
  Vec3 accel_bias = Vec3::Zero();  ///< m/s^2
  /// imu_noise: file: the densities and random walks of a Kalibr / EuRoC IMU sensor YAML, already put into the
  /// method's propagator_params at reading (plan_initial_state.cpp); kept here for summary.json.
  struct NoiseFile {
    std::string path;
    double gyro_noise_density = 0.0;   ///< rad/s/sqrt(Hz), as in the file
    double gyro_random_walk = 0.0;     ///< rad/s^2/sqrt(Hz)
    double accel_noise_density = 0.0;  ///< (m/s^2)/sqrt(Hz)
    double accel_random_walk = 0.0;    ///< (m/s^3)/sqrt(Hz)
    double inflation = 1.0;            ///< imu_noise_inflation, on the two noise densities
  };
  std::optional<NoiseFile> imu_noise_file;
  /// From a rest segment at the start of the IMU stream (initial_state.rest; applied by the method runner):
  bool bias_from_rest = false;        ///< bias: rest
  bool roll_pitch_from_rest = false;  ///< roll_pitch: rest (levelling)
  bool imu_noise_from_rest = false;   ///< imu_noise: rest: the propagator's declared `gyro_arw` and `accel_white`
                                      ///< are replaced by the rest's densities times noise_inflation before start
  bool gravity_from_rest = false;     ///< rest.gravity: rest: g = |mean f|, the propagator's `gravity` becomes
                                      ///< `constant` with `gravity_constant` = g (else g is the propagator's model)
  RestDetectionConfig rest;
  double noise_inflation = 1.0;       ///< factor on the rest's densities handed to the propagator
  bool uses_rest() const { return bias_from_rest || roll_pitch_from_rest || imu_noise_from_rest; }
};

struct MethodSpec {
  std::string name;
  /// `label:`: the display name of figures and summary.json ("" = the name); not inherited.
  std::string label;
  enum class Kind { kInertial, kPoseChannel } kind = Kind::kInertial;
  ChannelRef pose_channel;
  const PluginType* propagator = nullptr;
  Params propagator_params;
  Mark propagator_mark;
  ChannelRef imu;
  InitialStateSpec initial;
  const PluginType* filter = nullptr;
  Params filter_params;
  Mark filter_mark;
  double time_update_interval_s = 0.1;
  std::vector<AidingSpec> aiding;
  /// An aiding channel carries the reference's samples: it is the reference, or it and the reference come through
  /// pose channels only from one pose channel (a copy, a decimation, a degraded copy such as pose_degrader's:
  /// the reference's samples plus noise). Channels of another kind computed from the reference (a simulated IMU,
  /// structured-light frames) are measurements synthesised from it, not its samples, and do not count. The graph
  /// refuses such a method unless it says `score_against_aiding_source: true`; then this is true, the program
  /// warns, summary.json marks the method with a sentence, and the printed table marks its row.
  bool fuses_reference = false;
  /// With fuses_reference: how the first such aiding channel derives from the reference, e.g. "aiding channel
  /// 'mocap_link': it is computed from the reference: 'mocap_link.pose' <- 'mocap.pose'".
  std::string fused_reference_lineage;
};

struct RunPlan {
  std::string file;
  std::string config_dir;
  std::string config_hash;  ///< FNV-1a 64 of the merged configuration's canonical text, hex
  std::uint64_t seed = 0;
  double duration_s = 0.0;  ///< 0 = no crop
  double output_rate_hz = 10.0;
  /// `output.frame`: whose pose the trajectory files (and reference.*) hold: "body" (slvnav's body, x forward,
  /// y left, z up), or the name of a scenario node with a `sensor_to_body` rotation C_sb (v_b = C_sb v_s): the
  /// files then hold the sensor frame S, C_sw = C_bw C_sb (same position: sensor_to_body has no lever arm), so
  /// that they compare with the dataset's own ground truth in its own frame.
  std::string output_frame = "body";
  Mat3 output_C_sb = Mat3::Identity();
  /// `limits.max_samples`: the samples all scenario streams may hold together (56 bytes an IMU sample, 232 a pose,
  /// up to 376 any other kind: at most 4 GB at the default); a node emitting the one beyond it fails the run naming
  /// the node (run_scenario).
  std::uint64_t max_samples = 10'000'000;
  /// `limits.min_reference_coverage`: the share of a method's estimates that must lie inside the reference's span
  /// (scored); below it the evaluation is refused (evaluate()).
  double min_reference_coverage = 0.5;
  /// `limits.imu_gap_factor`: a step of a method's IMU channel longer than this multiple of its median step is a
  /// gap (counted and warned by run_scenario). A node that judges its own gaps (it declares gap_warn_factor, as
  /// imu_csv does) is not judged again.
  double imu_gap_factor = 5.0;
  /// `limits.imu_gaps`: warn (the propagator integrates a gap in one step), refuse (run_scenario fails the run at
  /// the first), split (run_method integrates each gap in steps of the channel's median step, see
  /// split_imu_gap()).
  enum class ImuGapPolicy { kWarn, kRefuse, kSplit } imu_gaps = ImuGapPolicy::kWarn;
  /// `metrics:`: what ATE and RPE every method gets (trajectory_metrics.hpp).
  TrajectoryMetricsOptions metrics;
  std::vector<ScenarioNode> nodes;  ///< in dependency order
  ChannelRef reference;
  std::string reference_name;
  std::vector<MethodSpec> methods;

  std::string channel_name(const ChannelRef& c) const;
  /// The indices of the methods a command chose (`chosen`, as given), or of every method when it chose none.
  std::vector<int> chosen_or_all(const std::vector<int>& chosen) const;
};

/// Reads `path`, loads the plugins it needs (plugin_paths, then the registry's defaults) and validates it.
/// Throws ConfigError with every problem found, or PluginLoadError. No plugin instance is created.
RunPlan build_plan(const std::string& path, PluginRegistry& registry);

/// The same from YAML text (`slvnav evaluate`'s generated comparison); `name` stands for the file in messages, and
/// relative paths are relative to the working directory. No plugin_paths.
RunPlan build_plan_from_text(const std::string& text, const std::string& name, PluginRegistry& registry);

/// The same from an already parsed tree (for tests and embedding). `registry` must be loaded.
RunPlan build_plan_from_tree(const ConfigNode& root, const std::string& file, const PluginRegistry& registry);

/// Seed of a node: a hash of the base seed and the node's name, so adding a node does not change the others.
std::uint64_t derive_seed(std::uint64_t base, const std::string& name);

std::uint64_t fnv1a64(const std::string& text);

/// The second stage of validation (`slvnav validate`, and before every run): creates each plugin of the plan and
/// calls configure() only, so that cross-parameter checks inside plugins are reported as configuration errors
/// (exit 2) with the node's file:line:col. Throws ConfigError with every failure found.
void configure_check(const RunPlan& plan, const PluginRegistry& registry);

}  // namespace slvnav::engine
