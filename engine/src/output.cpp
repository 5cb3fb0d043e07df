// Tables, CSV/TUM trajectories, summary.json, and the atomic output folder.
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/output_folder.hpp>
#include <slvnav/engine/streamed_file.hpp>
#include <slvnav/earth_model.hpp>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "method_files.hpp"
#include "text_format.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unistd.h>

namespace slvnav::engine {

namespace fs = boost::filesystem;
using Json = nlohmann::ordered_json;

/// summary.json's schema_version (docs/summary.schema.json).
constexpr int kSummarySchemaVersion = 1;

namespace {

/// q_bw of an estimate with w >= 0 (one sign for the same rotation in every file).
Eigen::Quaterniond positive_quaternion(const Mat3& C_bw) {
  Eigen::Quaterniond q(C_bw);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

// The per-sample files, row by row (method_files.hpp). Each row is one TextBuffer::Row, its size declared from its
// columns: numbers, then the other characters (separators, the newline, any text column).

/// A trajectory point's pose in the frame of the trajectory files (output.frame's: RunPlan::output_C_sb), computed
/// once for both of them.
struct OutputPose {
  Mat3 C;                ///< C_bw C_sb
  Eigen::Quaterniond q;  ///< positive_quaternion(C)
};

OutputPose output_pose(const RunPlan& plan, const TrajectoryPoint& p) {
  OutputPose pose;
  pose.C = p.C_bw * plan.output_C_sb;
  pose.q = positive_quaternion(pose.C);
  return pose;
}

constexpr const char* kTrajectoryCsvHeader =
    "t_ns,t_s,roll_deg,pitch_deg,heading_deg,east_m,north_m,up_m,v_east_m_s,v_north_m_s,v_up_m_s,qw,qx,qy,qz\n";

void trajectory_csv_row(TextBuffer& b, const OutputPose& pose, const TrajectoryPoint& tp, Timestamp t0) {
  const Vec3 e = euler_from_dcm(pose.C) * kRadToDeg;
  const Eigen::Quaterniond& q = pose.q;
  TextBuffer::Row r = b.row(15, 15);
  r.integer(tp.t).put(',').fixed(to_seconds(tp.t - t0), 6);
  for (int k = 0; k < 3; ++k) r.put(',').fixed(e[k], 6);
  for (int k = 0; k < 3; ++k) r.put(',').fixed(tp.p_w[k], 6);
  for (int k = 0; k < 3; ++k) r.put(',').fixed(tp.v_w[k], 6);
  r.put(',').fixed(q.w(), 9).put(',').fixed(q.x(), 9).put(',').fixed(q.y(), 9).put(',').fixed(q.z(), 9).put('\n');
}

/// The TUM file's comment lines: whose pose, in which frames, which conventions (readers of the format skip '#').
std::string tum_header(const RunPlan& plan, const std::string& what) {
  std::string frame = plan.output_frame == "body"
                          ? "slvnav's body frame (x forward, y left, z up)"
                          : "the sensor frame of node '" + plan.output_frame + "' (its sensor_to_body C_sb: v_body = "
                                                                               "C_sb v_sensor)";
  return "# slvnav " + std::string(SLVNAV_VERSION) + ": " + what + "; the pose of " + frame +
         " in the world frame of the scenario (that of the reference '" + plan.reference_name + "')\n"
         "# q = (qx, qy, qz, qw): Hamilton, unit, qw >= 0, rotating frame vectors into the world; t in s, x y z in m\n"
         "# timestamp tx ty tz qx qy qz qw\n";
}

void trajectory_tum_row(TextBuffer& b, const OutputPose& pose, const TrajectoryPoint& tp) {
  const Eigen::Quaterniond& q = pose.q;
  TextBuffer::Row r = b.row(9, 10);
  // Seconds with all nine nanosecond digits, from the integer time (no rounding through a double). A time before
  // the epoch is its magnitude after a sign ("-0.050000000"; C++'s / and % would give "0.-50000000").
  const std::uint64_t magnitude =
      tp.t < 0 ? 0 - static_cast<std::uint64_t>(tp.t) : static_cast<std::uint64_t>(tp.t);
  if (tp.t < 0) r.put('-');
  const std::uint64_t second = static_cast<std::uint64_t>(kNanosPerSecond);
  r.integer(magnitude / second).put('.').zero_padded(static_cast<std::int64_t>(magnitude % second), 9);
  for (int k = 0; k < 3; ++k) r.put(' ').fixed(tp.p_w[k], 6);
  r.put(' ').fixed(q.x(), 9).put(' ').fixed(q.y(), 9).put(' ').fixed(q.z(), 9).put(' ').fixed(q.w(), 9).put('\n');
}

constexpr const char* kErrorsCsvHeader =
    "t_s,roll_deg,pitch_deg,heading_deg,east_m,north_m,height_m,nees_attitude,nees_position\n";

void errors_csv_row(TextBuffer& b, const ErrorSample& s, Timestamp t0) {
  TextBuffer::Row r = b.row(1 + kNumErrorChannels + 2, kNumErrorChannels + 3);
  r.fixed(to_seconds(s.t - t0), 6);
  for (int k = 0; k < kNumErrorChannels; ++k) r.put(',').fixed(s.e[static_cast<std::size_t>(k)], 6);
  r.put(',');
  if (s.nees_att >= 0) r.general9(s.nees_att);  // empty where the method has no covariance
  r.put(',');
  if (s.nees_pos >= 0) r.general9(s.nees_pos);
  r.put('\n');
}

void updates_csv_header(TextBuffer& b) {
  b.put("t_s,aiding,formed,accepted,reason,dim,nis");
  for (const char* column : {",innovation_", ",innovation_sigma_", ",noise_sigma_"})
    for (int i = 0; i < kMaxMeasDim; ++i) b.put(column).integer(i);
  b.put(",model_state\n");
}

void updates_csv_row(TextBuffer& b, const UpdateRecord& u, Timestamp t0) {
  const std::string_view state(u.model_state);
  // Numbers: t, aiding, dim, nis and three columns per measurement row; characters: the two flags, the two texts,
  // a comma before every column but the first, the newline.
  TextBuffer::Row r = b.row(4 + 3 * kMaxMeasDim, 2 + u.reason.size() + state.size() + (7 + 3 * kMaxMeasDim) + 1);
  // Columns beyond the measurement's dimension stay empty.
  auto columns = [&](const UpdateResult& res, const Linearization::Vector& v) {
    for (int i = 0; i < kMaxMeasDim; ++i) {
      r.put(',');
      if (i < res.dim) r.general9(v[i]);
    }
  };
  r.fixed(to_seconds(u.t - t0), 6).put(',').integer(u.aiding).put(',').put(u.formed ? '1' : '0').put(',');
  r.put(u.result.accepted ? '1' : '0').put(',').put(u.reason).put(',').integer(u.result.dim).put(',');
  r.general9(u.result.nis);
  columns(u.result, u.result.innovation);
  columns(u.result, u.result.innovation_sigma);
  columns(u.result, u.result.noise_sigma);
  r.put(',').put(state).put('\n');
}

}  // namespace

TrajectoryFiles::TrajectoryFiles(const fs::path& stem, const RunPlan& plan, const std::string& what, Timestamp t0)
    : plan_(plan), t0_(t0), csv_(stem.string() + ".csv"), tum_(stem.string() + ".tum") {
  csv_.write(kTrajectoryCsvHeader);
  tum_.write(tum_header(plan, what));
}

void TrajectoryFiles::point(const TrajectoryPoint& tp) {
  const OutputPose pose = output_pose(plan_, tp);
  row_.clear();
  trajectory_csv_row(row_, pose, tp, t0_);
  csv_.write(row_.str());
  row_.clear();
  trajectory_tum_row(row_, pose, tp);
  tum_.write(row_.str());
}

void TrajectoryFiles::close() {
  csv_.close();
  tum_.close();
}

namespace {

/// The method's folder, made before its files are opened in it.
const fs::path& created(const fs::path& dir) {
  boost::system::error_code ec;
  fs::create_directory(dir, ec);
  if (ec) throw RuntimeError("cannot create '" + dir.string() + "': " + ec.message());
  return dir;
}

}  // namespace

MethodFiles::MethodFiles(const fs::path& dir, const RunPlan& plan, const std::string& method, Timestamp t0)
    : dir_(created(dir)), t0_(t0), trajectory_(dir / "trajectory", plan, "method '" + method + "'", t0),
      errors_((dir / "errors.csv").string()) {
  errors_.write(kErrorsCsvHeader);
}

void MethodFiles::point(const TrajectoryPoint& tp) { trajectory_.point(tp); }

void MethodFiles::error(const ErrorSample& e) {
  row_.clear();
  errors_csv_row(row_, e, t0_);
  errors_.write(row_.str());
}

void MethodFiles::update(const UpdateRecord& u) {
  row_.clear();
  if (!updates_) {
    updates_.emplace((dir_ / "updates.csv").string());
    updates_csv_header(row_);
  }
  updates_csv_row(row_, u, t0_);
  updates_->write(row_.str());
}

void MethodFiles::close() {
  trajectory_.close();
  errors_.close();
  if (updates_) updates_->close();
}

namespace {

Json report_json(const Report& r) {
  Json j;
  j["counters"] = Json::object();
  for (const auto& kv : r.counters) j["counters"][kv.first] = kv.second;
  j["warnings_total"] = r.warnings_total;
  j["warnings_first"] = r.warnings;
  return j;
}

Json vec_json(const Vec3& v, double scale = 1.0) { return Json::array({v.x() * scale, v.y() * scale, v.z() * scale}); }

/// The rest-segment initialisation of one method (rest_init.hpp): what was detected, estimated and handed on.
/// Vectors are body-frame x, y, z (gyro, accelerometer) or world E, N, U (attitude sigma); times from the run's t0.
Json rest_init_json(const MethodSpec& spec, const RestInitReport& r, Timestamp t0) {
  const InitialStateSpec& init = spec.initial;
  const RestSegment& seg = r.segment;
  const RestStatistics& st = r.stats;
  const RestInitResult& res = r.result;
  constexpr double kDegH = kRadToDeg * 3600.0;        // rad/s -> deg/h
  constexpr double kDegSqrtH = kRadToDeg * 60.0;      // rad/sqrt(s) -> deg/sqrt(h)
  constexpr double kUgSqrtHz = 1e6 / earth::kStandardGravity;  // (m/s^2)/sqrt(Hz) -> ug/sqrt(Hz)
  Json j;
  j["uses"] = {{"bias", init.bias_from_rest        ? "rest"
                        : init.bias_from_reference ? "reference"
                        : init.bias_given          ? "given"
                                                   : "zero"},
               {"roll_pitch", init.roll_pitch_from_rest ? "rest" : "pose"},
               {"imu_noise", init.imu_noise_from_rest ? "rest" : init.imu_noise_file ? "file" : "propagator"}};
  j["detection"] = {{"window_s", init.rest.window_s},
                    {"gyro_threshold_deg_s", init.rest.gyro_threshold * kRadToDeg},
                    {"accel_threshold_m_s2", init.rest.accel_threshold},
                    {"min_duration_s", init.rest.min_duration_s},
                    {"max_duration_s", init.rest.max_duration_s}};
  j["t_start_s"] = to_seconds(seg.t_begin - t0);
  j["t_end_s"] = to_seconds(seg.t_end - t0);
  j["duration_s"] = st.duration_s;
  j["samples"] = st.samples;
  j["windows"] = st.windows;
  j["ended_by"] = seg.ended_by;
  if (seg.ended_by == "motion") {
    j["motion_from_s"] = to_seconds(seg.t_motion - t0);
    j["motion_gyro_change_deg_s"] = seg.gyro_change * kRadToDeg;
    j["motion_accel_change_m_s2"] = seg.accel_change;
  }
  j["rest_gyro_change_max_deg_s"] = seg.gyro_change_max_rest * kRadToDeg;
  j["rest_accel_change_max_m_s2"] = seg.accel_change_max_rest;
  j["mean_gyro_rad_s"] = vec_json(st.mean_gyro);
  j["mean_specific_force_m_s2"] = vec_json(st.mean_accel);
  j["specific_force_norm_m_s2"] = res.specific_force_norm;
  j["gravity_m_s2"] = r.gravity;
  j["gravity_from"] = r.gravity_from_rest ? "rest" : "propagator";
  const Vec3 e = euler_from_dcm(res.C_bw) * kRadToDeg;
  j["roll_deg"] = e.x();
  j["pitch_deg"] = e.y();
  j["heading_deg"] = e.z();
  j["gyro_bias_rad_s"] = vec_json(res.bias_gyro);
  j["gyro_bias_deg_h"] = vec_json(res.bias_gyro, kDegH);
  j["accel_bias_m_s2"] = vec_json(res.bias_accel);
  j["gyro_sigma_deg_s"] = vec_json(st.sigma_gyro, kRadToDeg);
  j["accel_sigma_m_s2"] = vec_json(st.sigma_accel);
  j["gyro_mean_sem_deg_h"] = vec_json(st.sem_gyro, kDegH);
  j["accel_mean_sem_m_s2"] = vec_json(st.sem_accel);
  j["gyro_arw_deg_sqrt_h"] = vec_json(st.gyro_density, kDegSqrtH);
  j["accel_white_ug_sqrt_hz"] = vec_json(st.accel_density, kUgSqrtHz);
  j["gyro_arw_isotropic_deg_sqrt_h"] = isotropic_density(st.gyro_density) * kDegSqrtH;
  j["accel_white_isotropic_ug_sqrt_hz"] = isotropic_density(st.accel_density) * kUgSqrtHz;
  if (r.noise_applied) {
    j["noise_inflation"] = r.noise_inflation;
    j["propagator_gyro_arw_deg_sqrt_h"] = r.gyro_arw * kDegSqrtH;
    j["propagator_accel_white_ug_sqrt_hz"] = r.accel_white * kUgSqrtHz;
  }
  j["p0_sigma"] = {{"attitude_deg", vec_json(r.p0_sigma_attitude, kRadToDeg)},
                   {"gyro_bias_deg_h", vec_json(r.p0_sigma_gyro_bias, kDegH)},
                   {"accel_bias_m_s2", vec_json(r.p0_sigma_accel_bias)}};
  return j;
}


Json plugins_json(const PluginRegistry& registry) {
  Json libs = Json::array();
  // Every library found, also those a plugin index kept from loading (plugin_registry.hpp): the same list as
  // when every library was loaded.
  for (const auto& lib : registry.known_libraries())
    libs.push_back({{"library", lib.name}, {"version", lib.version}, {"path", lib.path}});
  return libs;
}

/// Per scenario node: its type, counters, warnings and how many samples each output port produced.
Json scenario_json(const RunPlan& plan, const ScenarioData& scenario) {
  Json nodes = Json::object();
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
    Json node = report_json(scenario.reports[i]);
    node["type"] = plan.nodes[i].type->type_name;
    Json samples = Json::object();
    for (std::size_t p = 0; p < scenario.outputs[i].size(); ++p)
      samples[plan.nodes[i].type->output(p).name] = scenario.outputs[i][p].recorded();
    node["samples"] = samples;
    nodes[plan.nodes[i].name] = node;
  }
  return nodes;
}

/// The initial biases written in the YAML (bias: given) and the IMU noise file (imu_noise: file), as used; null
/// when the method has neither (the block is then left out).
Json given_inputs_json(const MethodSpec& spec) {
  const InitialStateSpec& init = spec.initial;
  Json j;
  if (init.bias_given) {
    j["gyro_bias_rad_s"] = {init.gyro_bias.x(), init.gyro_bias.y(), init.gyro_bias.z()};
    j["accel_bias_m_s2"] = {init.accel_bias.x(), init.accel_bias.y(), init.accel_bias.z()};
  }
  if (const auto& nf = init.imu_noise_file) {
    j["imu_noise_file"] = {{"path", nf->path},
                           {"gyroscope_noise_density_rad_s_sqrt_hz", nf->gyro_noise_density},
                           {"gyroscope_random_walk_rad_s2_sqrt_hz", nf->gyro_random_walk},
                           {"accelerometer_noise_density_m_s2_sqrt_hz", nf->accel_noise_density},
                           {"accelerometer_random_walk_m_s3_sqrt_hz", nf->accel_random_walk},
                           {"inflation", nf->inflation}};
  }
  return j;
}

Json stats_json(const ErrorStats& s) {
  if (s.count == 0) return {{"count", 0}};
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"max", s.max}, {"count", s.count}};
}

/// The options of every method's trajectory_metrics (summary.json's trajectory_metrics_options).
Json metrics_options_json(const TrajectoryMetricsOptions& o) {
  Json alignments = Json::array();
  for (Alignment a : o.alignments) alignments.push_back(alignment_word(a));
  Json j = {{"alignment", alignments}, {"align_first_poses", o.align_first_poses}, {"align_first_s", o.align_first_s}};
  if (o.rpe_lengths_m.empty()) j["rpe_length_fractions"] = o.rpe_length_fractions;
  else j["rpe_lengths_m"] = o.rpe_lengths_m;
  return j;
}

/// ATE per alignment (keyed by its word, in the options' order: the first is the headline) and RPE per length
/// (trajectory_metrics.hpp); a refused part holds only its reason.
Json trajectory_metrics_json(const TrajectoryMetrics& m) {
  Json j = {{"pairs", m.pairs}, {"duration_s", m.duration_s}};
  if (!m.refused.empty()) {
    j["refused"] = m.refused;
    return j;
  }
  Json ate = Json::object();
  for (const AteResult& a : m.ate) {
    if (!a.refused.empty()) {
      ate[alignment_word(a.alignment)] = {{"refused", a.refused}};
      continue;
    }
    Json R = Json::array();
    for (int r = 0; r < 3; ++r) R.push_back({a.transform.R(r, 0), a.transform.R(r, 1), a.transform.R(r, 2)});
    ate[alignment_word(a.alignment)] = {
        {"translation_m", stats_json(a.translation_m)},
        {"rotation_deg", stats_json(a.rotation_deg)},
        {"pairs_aligned", a.pairs_aligned},
        {"transform", {{"scale", a.transform.scale}, {"R", R}, {"t_m", vec_json(a.transform.t)}}}};
  }
  j["ate"] = ate;
  if (!m.rpe.refused.empty()) {
    j["rpe"] = {{"refused", m.rpe.refused}};
    return j;
  }
  Json lengths = Json::array();
  for (const RpeLength& l : m.rpe.lengths)
    lengths.push_back({{"length_m", l.length_m},
                       {"translation_m", stats_json(l.translation_m)},
                       {"translation_percent", stats_json(l.translation_percent)},
                       {"rotation_deg", stats_json(l.rotation_deg)}});
  j["rpe"] = {{"path_length_m", m.rpe.path_length_m}, {"scale", m.rpe.scale}, {"lengths", lengths}};
  return j;
}

/// One method's entry of summary.json: what it is made of, its metrics, its aiding epochs and its reports.
Json method_json(const RunPlan& plan, const MethodSpec& spec, const MethodResult& m, const Evaluation& ev,
                 Timestamp t0) {
  Json mj;
  if (!spec.label.empty()) mj["label"] = spec.label;
  mj["kind"] = spec.kind == MethodSpec::Kind::kPoseChannel ? "pose_channel" : "inertial";
  if (spec.propagator) mj["propagator"] = spec.propagator->type_name;
  if (spec.filter) mj["filter"] = spec.filter->type_name;
  if (spec.fuses_reference) {
    // Allowed by the file (graph.cpp refuses it otherwise): say so where the numbers are read.
    mj["scored_against_aiding_source"] = true;
    mj["scored_against_aiding_source_note"] =
        "score_against_aiding_source: true: this method fuses the samples it is scored against (" +
        spec.fused_reference_lineage + "); its errors measure how well it removes the noise added to those "
        "samples, not its accuracy against an independent reference, and the reference's own error is invisible";
  }
  if (!spec.aiding.empty()) {
    Json aiding = Json::array();
    for (std::size_t a = 0; a < spec.aiding.size(); ++a) {
      Json aj = {{"channel", plan.channel_name(spec.aiding[a].channel)}, {"model", spec.aiding[a].model->type_name},
                 {"latency_s", spec.aiding[a].latency_s}};
      if (a < m.nominal_noise_sigma.size() && !m.nominal_noise_sigma[a].empty()) {
        // One row a line, each with its unit: the rows of one model mix units (rad and m).
        Json rows = Json::array();
        for (std::size_t i = 0; i < m.nominal_noise_sigma[a].size(); ++i)
          rows.push_back({{"sigma", m.nominal_noise_sigma[a][i]}, {"unit", m.nominal_noise_units[a][i]}});
        aj["nominal_noise"] = rows;
      }
      aiding.push_back(aj);
    }
    mj["aiding"] = aiding;
  }
  Json metrics = Json::object();
  for (int c = 0; c < kNumErrorChannels; ++c) {
    const ChannelStats& s = ev.stats[static_cast<std::size_t>(c)];
    metrics[kErrorChannelNames[c]] = {{"unit", kErrorChannelUnits[c]}, {"rmse", s.rmse}, {"mean", s.mean}, {"max_abs", s.max_abs}};
  }
  mj["metrics"] = metrics;
  mj["samples_scored"] = ev.scored;
  mj["samples_outside_reference"] = ev.unscored;
  if (ev.mean_nees_att >= 0) mj["mean_nees_attitude"] = ev.mean_nees_att;
  if (ev.mean_nees_pos >= 0) mj["mean_nees_position"] = ev.mean_nees_pos;
  if (ev.trajectory.computed) mj["trajectory_metrics"] = trajectory_metrics_json(ev.trajectory);
  const UpdateTally& u = m.tally;
  mj["aiding_epochs"] = u.epochs;
  mj["updates_formed"] = u.formed;
  mj["updates_accepted"] = u.accepted;
  if (u.accepted > 0) mj["mean_nis_accepted"] = u.nis_sum_accepted / static_cast<double>(u.accepted);
  const Json rep = report_json(m.report);
  mj["counters"] = rep["counters"];
  mj["warnings_total"] = rep["warnings_total"];
  mj["warnings_first"] = rep["warnings_first"];
  if (m.rest_init) mj["initial_state_rest"] = rest_init_json(spec, *m.rest_init, t0);
  if (Json given = given_inputs_json(spec); !given.is_null()) mj["initial_state_given"] = std::move(given);
  return mj;
}

/// summary.json: the run's provenance (version, file, hash, seed, plugin libraries), the scenario and every method.
Json summary_json(const RunPlan& plan, const PluginRegistry& registry, const ComparisonResult& r,
                  const std::vector<int>& idx) {
  Json summary;
  // docs/summary.schema.json describes this version; any key added, renamed or removed changes the number.
  summary["schema_version"] = kSummarySchemaVersion;
  summary["slvnav_version"] = SLVNAV_VERSION;
  summary["config_file"] = plan.file;
  summary["config_hash"] = plan.config_hash;
  summary["seed"] = plan.seed;
  summary["duration_s"] = plan.duration_s;
  summary["reference"] = plan.channel_name(plan.reference);
  summary["trajectory_frame"] = plan.output_frame;
  summary["trajectory_metrics_options"] = metrics_options_json(plan.metrics);
  summary["plugins"] = plugins_json(registry);
  summary["scenario"] = scenario_json(plan, r.scenario);
  Json methods = Json::object();
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const MethodSpec& spec = plan.methods[static_cast<std::size_t>(idx[k])];
    methods[spec.name] = method_json(plan, spec, r.methods[k], r.evaluations[k], r.scenario.t0);
  }
  summary["methods"] = methods;
  return summary;
}

/// <method>/ of a result held in memory (RowPolicy::kKeep): the files a streamed run writes as it goes.
void write_method_files(const fs::path& dir, const RunPlan& plan, const MethodResult& m, const Evaluation& ev,
                        Timestamp t0) {
  MethodFiles files(dir, plan, m.name, t0);
  for (const TrajectoryPoint& tp : m.trajectory) files.point(tp);
  for (const ErrorSample& e : ev.series) files.error(e);
  for (const UpdateRecord& u : m.updates) files.update(u);
  files.close();
}

}  // namespace

std::string format_table(const RunPlan& plan, const ComparisonResult& r, const std::vector<int>& chosen,
                         const std::string& what) {
  const std::vector<int> idx = plan.chosen_or_all(chosen);
  std::size_t w = 14;
  for (int i : idx) {
    const MethodSpec& spec = plan.methods[static_cast<std::size_t>(i)];
    w = std::max(w, spec.name.size() + (spec.fuses_reference ? 4 : 2));  // room for the mark " *" (below)
  }
  std::ostringstream os;
  const char* title = what == "rmse" ? "RMSE" : what == "mean" ? "Mean error" : "Max |error|";
  std::string head = title;
  head.resize(w, ' ');
  os << head;
  os << channel_column_heads(11);
  os << '\n';
  bool any_marked = false;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const MethodSpec& spec = plan.methods[static_cast<std::size_t>(idx[k])];
    // A method scored against the samples it fuses is marked on its row and explained below the table.
    std::string name = spec.name + (spec.fuses_reference ? " *" : "");
    any_marked = any_marked || spec.fuses_reference;
    name.resize(w, ' ');
    os << name;
    const Evaluation& ev = r.evaluations[k];
    for (int c = 0; c < kNumErrorChannels; ++c) {
      const ChannelStats& s = ev.stats[static_cast<std::size_t>(c)];
      const double v = what == "rmse" ? s.rmse : what == "mean" ? s.mean : s.max_abs;
      os << table_cell(ev.scored > 0, v, 11);
    }
    os << '\n';
  }
  if (any_marked)
    os << "* scored against the samples it fuses (score_against_aiding_source: true): not an independent accuracy\n";
  return os.str();
}

std::string format_metrics_table(const RunPlan& plan, const ComparisonResult& r, const std::vector<int>& chosen) {
  const std::vector<int> idx = plan.chosen_or_all(chosen);
  std::vector<std::string> names;
  std::vector<const TrajectoryMetrics*> metrics;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const MethodSpec& spec = plan.methods[static_cast<std::size_t>(idx[k])];
    names.push_back(spec.name + (spec.fuses_reference ? " *" : ""));  // format_table's mark and footnote
    metrics.push_back(&r.evaluations[k].trajectory);
  }
  return format_trajectory_metrics(names, metrics, plan.metrics);
}

void write_reference_files(const fs::path& folder, const RunPlan& plan, const ScenarioData& scenario) {
  // The reference beside the estimates, in their frame, so that no run needs a method to see it.
  TrajectoryFiles ref(folder / "reference", plan, "the reference '" + plan.reference_name + "'", scenario.t0);
  for (StreamReader p(scenario.stream(plan.reference)); !p.done(); p.next()) ref.point(trajectory_point(p.get<PoseSample>()));
  ref.close();
}

namespace {

/// summary.json, table.txt and (rows kept in memory) the reference's files: the calling thread's share of
/// write_outputs.
void write_summary_and_tables(const fs::path& tmp, const RunPlan& plan, const PluginRegistry& registry,
                              const ComparisonResult& r, const std::vector<int>& idx) {
  write_file((tmp / "summary.json").string(), summary_json(plan, registry, r, idx).dump(2) + "\n");
  // kWrite: run_comparison's workers wrote the reference's files beside the methods'.
  if (r.rows == RowPolicy::kKeep) write_reference_files(tmp, plan, r.scenario);
  const std::string metrics = format_metrics_table(plan, r, idx);
  write_file((tmp / "table.txt").string(), format_table(plan, r, idx, "rmse") + "\n" + format_table(plan, r, idx, "mean") + "\n" +
                                    format_table(plan, r, idx, "max") + (metrics.empty() ? "" : "\n" + metrics));
}

}  // namespace

void write_outputs(StagedFolder& folder, const RunPlan& plan, const PluginRegistry& registry,
                   const ComparisonResult& r, const std::vector<int>& chosen, const OutputExtras& extras,
                   int threads) {
  if (r.rows == RowPolicy::kDrop)
    throw std::logic_error("write_outputs: the comparison's rows were dropped (RowPolicy::kDrop)");
  const std::vector<int> idx = plan.chosen_or_all(chosen);
  const fs::path& tmp = folder.path();
  // kWrite: the methods' threads wrote their files as they ran. kKeep: the per-sample files are most of the bytes
  // and of the formatting: one method at a time per thread, each into its own folder; the calling thread writes
  // summary.json and the tables first, then joins in: `threads` in all.
  const std::size_t n = r.rows == RowPolicy::kKeep ? idx.size() : 0;
  std::vector<std::exception_ptr> failures(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (std::size_t k = next++; k < n; k = next++) {
      try {
        write_method_files(tmp / plan.methods[static_cast<std::size_t>(idx[k])].name, plan, r.methods[k],
                           r.evaluations[k], r.scenario.t0);
      } catch (...) {
        failures[k] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(threads, static_cast<int>(n) + 1); ++t) pool.emplace_back(worker);
  std::exception_ptr own;
  try {
    write_summary_and_tables(tmp, plan, registry, r, idx);
  } catch (...) {
    own = std::current_exception();  // thrown once the workers are joined: they write into the folder
  }
  worker();
  for (auto& t : pool) t.join();
  for (const auto& f : failures)
    if (f) std::rethrow_exception(f);
  if (own) std::rethrow_exception(own);
  for (const auto& f : extras.files) write_file((tmp / f.first).string(), f.second);
  if (extras.before_commit) extras.before_commit(tmp.string());
  folder.commit();
}

void write_outputs(const std::string& dir, const RunPlan& plan, const PluginRegistry& registry,
                   const ComparisonResult& r, const std::vector<int>& chosen, const OutputExtras& extras,
                   int threads) {
  if (r.rows != RowPolicy::kKeep)
    throw std::logic_error(r.rows == RowPolicy::kWrite
                               ? "write_outputs: a comparison written as it ran (RowPolicy::kWrite) is committed with "
                                 "the StagedFolder it was written into"
                               : "write_outputs: the comparison's rows were dropped (RowPolicy::kDrop)");
  StagedFolder folder(dir);
  write_outputs(folder, plan, registry, r, chosen, extras, threads);
}

}  // namespace slvnav::engine
