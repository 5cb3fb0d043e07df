// slvnav engine: `slvnav evaluate ESTIMATE REFERENCE` (main.cpp) as a comparison of one method. The two files are
// read by the csv_io plugin's mocap_csv reader, the estimate scored as a pose_channel method named `estimate`
// against the reference, with ATE and RPE as the `metrics:` block says (trajectory_metrics.hpp). So the files, the
// scoring, the checks and the output folder are exactly compare's: evaluate_config_text() writes that comparison
// as a configuration, which main.cpp builds like a file (build_plan_from_text), runs and writes with
// write_outputs (plus the configuration itself as evaluate.yaml, which `slvnav compare` re-runs).
#pragma once

#include <string>

namespace slvnav::engine {

/// The formats of `slvnav evaluate --estimate-format / --reference-format`: tum (t[s] tx ty tz qx qy qz qw, as
/// <method>/trajectory.tum), slvnav_csv (a compare's <method>/trajectory.csv), and mocap_csv's euroc_gt, vicon0
/// and vicon2gt. Each file gives C_bw (body -> world) and p_w (m) of one body frame.
inline constexpr const char* kEvaluateFormats = "tum|slvnav_csv|euroc_gt|vicon0|vicon2gt";

/// What the command line asked for. Flag values are the text given ("" = the default); lists are comma-separated.
struct EvaluateRequest {
  std::string estimate_file, reference_file;      ///< made absolute by evaluate_config_text
  std::string estimate_format, reference_format;  ///< one of kEvaluateFormats, or "" = guess_trajectory_format
  /// mocap_csv's sensor_to_body (9 numbers, row-major C_sb) of each file, "" = identity: a file whose body
  /// frame differs from the other's (EuRoC ground truth in the IMU frame against a slvnav body frame).
  std::string estimate_sensor_to_body, reference_sensor_to_body;
  /// The keys of `metrics:` (graph.hpp): alignment, align_first_poses, align_first_s, rpe_lengths_m,
  /// rpe_length_fractions.
  std::string alignment, align_first_poses, align_first_s, rpe_lengths_m, rpe_length_fractions;
};

/// The format of `file` when none is given: tum for *.tum and *.txt, slvnav_csv for a file whose first line is
/// trajectory.csv's header; otherwise throws RuntimeError asking for the flag (the other CSV layouts do not say
/// which they are).
std::string guess_trajectory_format(const std::string& file);

/// The comparison as YAML text. Throws RuntimeError naming the flag when a value is not a plain word, number or
/// comma-separated list of them (the text goes into YAML unquoted; everything else is checked where the
/// configuration is built, with the messages of a file).
std::string evaluate_config_text(const EvaluateRequest& request);

}  // namespace slvnav::engine
