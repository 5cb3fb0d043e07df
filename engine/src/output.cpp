// Tables, CSV/TUM trajectories, summary.json, and the atomic output folder.
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/earth_model.hpp>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace slvnav::engine {

namespace fs = boost::filesystem;
using Json = nlohmann::ordered_json;

namespace {

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string sci(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

std::vector<int> all_or(const RunPlan& plan, const std::vector<int>& chosen) {
  if (!chosen.empty()) return chosen;
  std::vector<int> all;
  for (std::size_t i = 0; i < plan.methods.size(); ++i) all.push_back(static_cast<int>(i));
  return all;
}

/// Writes a file inside the temporary folder; any failure becomes a RuntimeError naming the file.
void write_file(const fs::path& path, const std::string& content) {
  std::ofstream out(path.string(), std::ios::binary | std::ios::trunc);
  if (!out) throw RuntimeError("cannot write '" + path.string() + "'");
  out << content;
  out.close();
  if (!out) throw RuntimeError("cannot write '" + path.string() + "' (disk full?)");
}

std::string trajectory_csv(const MethodResult& m, Timestamp t0) {
  std::ostringstream os;
  os << "t_ns,t_s,roll_deg,pitch_deg,heading_deg,east_m,north_m,up_m,v_east_m_s,v_north_m_s,v_up_m_s,qw,qx,qy,qz\n";
  for (const auto& p : m.trajectory) {
    const Vec3 e = euler_from_dcm(p.C_bw) * kRadToDeg;
    Eigen::Quaterniond q(p.C_bw);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    os << p.t << ',' << fixed(to_seconds(p.t - t0), 6);
    for (int k = 0; k < 3; ++k) os << ',' << fixed(e[k], 6);
    for (int k = 0; k < 3; ++k) os << ',' << fixed(p.p_w[k], 6);
    for (int k = 0; k < 3; ++k) os << ',' << fixed(p.v_w[k], 6);
    os << ',' << fixed(q.w(), 9) << ',' << fixed(q.x(), 9) << ',' << fixed(q.y(), 9) << ',' << fixed(q.z(), 9) << '\n';
  }
  return os.str();
}

std::string trajectory_tum(const MethodResult& m) {
  std::ostringstream os;
  os << "# timestamp tx ty tz qx qy qz qw\n";
  for (const auto& p : m.trajectory) {
    Eigen::Quaterniond q(p.C_bw);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    char ts[48];
    std::snprintf(ts, sizeof(ts), "%lld.%09lld", static_cast<long long>(p.t / kNanosPerSecond),
                  static_cast<long long>(p.t % kNanosPerSecond));
    os << ts << ' ' << fixed(p.p_w.x(), 6) << ' ' << fixed(p.p_w.y(), 6) << ' ' << fixed(p.p_w.z(), 6) << ' '
       << fixed(q.x(), 9) << ' ' << fixed(q.y(), 9) << ' ' << fixed(q.z(), 9) << ' ' << fixed(q.w(), 9) << '\n';
  }
  return os.str();
}

std::string errors_csv(const Evaluation& ev, Timestamp t0) {
  std::ostringstream os;
  os << "t_s,roll_deg,pitch_deg,heading_deg,east_m,north_m,height_m,nees_attitude,nees_position\n";
  for (const auto& s : ev.series) {
    os << fixed(to_seconds(s.t - t0), 6);
    for (int k = 0; k < kNumErrorChannels; ++k) os << ',' << fixed(s.e[static_cast<std::size_t>(k)], k < 3 ? 6 : 6);
    os << ',' << (s.nees_att >= 0 ? sci(s.nees_att) : "") << ',' << (s.nees_pos >= 0 ? sci(s.nees_pos) : "") << '\n';
  }
  return os.str();
}

std::string updates_csv(const MethodResult& m, Timestamp t0) {
  std::ostringstream os;
  os << "t_s,aiding,formed,accepted,reason,dim,nis";
  for (int i = 0; i < kMaxMeasDim; ++i) os << ",innovation_" << i;
  for (int i = 0; i < kMaxMeasDim; ++i) os << ",innovation_sigma_" << i;
  for (int i = 0; i < kMaxMeasDim; ++i) os << ",noise_sigma_" << i;
  os << ",model_state\n";
  for (const auto& u : m.updates) {
    os << fixed(to_seconds(u.t - t0), 6) << ',' << u.aiding << ',' << (u.formed ? 1 : 0) << ','
       << (u.result.accepted ? 1 : 0) << ',' << u.reason << ',' << u.result.dim << ',' << sci(u.result.nis);
    for (int i = 0; i < kMaxMeasDim; ++i) os << ',' << (i < u.result.dim ? sci(u.result.innovation[i]) : "");
    for (int i = 0; i < kMaxMeasDim; ++i) os << ',' << (i < u.result.dim ? sci(u.result.innovation_sigma[i]) : "");
    for (int i = 0; i < kMaxMeasDim; ++i) os << ',' << (i < u.result.dim ? sci(u.result.noise_sigma[i]) : "");
    os << ',' << u.model_state << '\n';
  }
  return os.str();
}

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
  j["uses"] = {{"bias", init.bias_from_rest ? "rest" : init.bias_from_reference ? "reference" : "zero"},
               {"roll_pitch", init.roll_pitch_from_rest ? "rest" : "pose"},
               {"imu_noise", init.imu_noise_from_rest ? "rest" : "propagator"}};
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

}  // namespace

std::string format_table(const RunPlan& plan, const ComparisonResult& r, const std::vector<int>& chosen,
                         const std::string& what) {
  const std::vector<int> idx = all_or(plan, chosen);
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
  const char* cols[] = {"Roll/deg", "Pitch/deg", "Head/deg", "East/m", "North/m", "Height/m"};
  for (const char* c : cols) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%11s", c);
    os << buf;
  }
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
      char buf[32];
      if (ev.series.empty()) std::snprintf(buf, sizeof(buf), "%11s", "n/a");
      else std::snprintf(buf, sizeof(buf), std::abs(v) >= 1e4 ? "%11.3e" : "%11.4f", v);
      os << buf;
    }
    os << '\n';
  }
  if (any_marked)
    os << "* scored against the samples it fuses (score_against_aiding_source: true): not an independent accuracy\n";
  return os.str();
}

void write_outputs(const std::string& dir, const RunPlan& plan, const PluginRegistry& registry,
                   const ComparisonResult& r, const std::vector<int>& chosen, const OutputExtras& extras) {
  const std::vector<int> idx = all_or(plan, chosen);
  const fs::path final_dir = fs::absolute(fs::path(dir)).lexically_normal();
  const fs::path parent = final_dir.parent_path();
  boost::system::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw RuntimeError("cannot create the output folder's parent '" + parent.string() + "': " + ec.message());
  if (fs::exists(final_dir) && !fs::is_directory(final_dir))
    throw RuntimeError("output path '" + final_dir.string() + "' exists and is not a folder");
  const std::string stem = final_dir.filename().string();
  const fs::path tmp = parent / ("." + stem + ".tmp-" + std::to_string(::getpid()));
  const fs::path old = parent / ("." + stem + ".old-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  fs::create_directory(tmp, ec);
  if (ec) throw RuntimeError("cannot write the output folder '" + final_dir.string() + "': " + ec.message());
  try {
    Json summary;
    summary["slvnav_version"] = SLVNAV_VERSION;
    summary["config_file"] = plan.file;
    summary["config_hash"] = plan.config_hash;
    summary["seed"] = plan.seed;
    summary["duration_s"] = plan.duration_s;
    summary["reference"] = plan.channel_name(plan.reference);
    Json libs = Json::array();
    for (const auto& lib : registry.libraries())
      libs.push_back({{"library", lib->name}, {"version", lib->version}, {"path", lib->path}});
    summary["plugins"] = libs;
    Json scenario = Json::object();
    for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
      Json node = report_json(r.scenario.reports[i]);
      node["type"] = plan.nodes[i].type->type_name;
      Json samples = Json::object();
      for (std::size_t p = 0; p < r.scenario.outputs[i].size(); ++p)
        samples[plan.nodes[i].type->output(p).name] = r.scenario.outputs[i][p].samples.size();
      node["samples"] = samples;
      scenario[plan.nodes[i].name] = node;
    }
    summary["scenario"] = scenario;
    Json methods = Json::object();
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const MethodSpec& spec = plan.methods[static_cast<std::size_t>(idx[k])];
      const MethodResult& m = r.methods[k];
      const Evaluation& ev = r.evaluations[k];
      Json mj;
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
          if (a < m.nominal_noise_sigma.size()) aj["nominal_noise_sigma"] = m.nominal_noise_sigma[a];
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
      mj["samples_scored"] = ev.series.size();
      mj["samples_outside_reference"] = ev.unscored;
      if (ev.mean_nees_att >= 0) mj["mean_nees_attitude"] = ev.mean_nees_att;
      if (ev.mean_nees_pos >= 0) mj["mean_nees_position"] = ev.mean_nees_pos;
      std::size_t accepted = 0, formed = 0;
      double nis_sum = 0.0;
      for (const auto& u : m.updates) {
        formed += u.formed ? 1 : 0;
        if (u.result.accepted) {
          ++accepted;
          nis_sum += u.result.nis;
        }
      }
      mj["aiding_epochs"] = m.updates.size();
      mj["updates_formed"] = formed;
      mj["updates_accepted"] = accepted;
      if (accepted > 0) mj["mean_nis_accepted"] = nis_sum / static_cast<double>(accepted);
      const Json rep = report_json(m.report);
      mj["counters"] = rep["counters"];
      mj["warnings_total"] = rep["warnings_total"];
      mj["warnings_first"] = rep["warnings_first"];
      if (m.rest_init) mj["initial_state_rest"] = rest_init_json(spec, *m.rest_init, r.scenario.t0);
      methods[spec.name] = mj;

      const fs::path md = tmp / spec.name;
      fs::create_directory(md, ec);
      if (ec) throw RuntimeError("cannot create '" + md.string() + "': " + ec.message());
      write_file(md / "trajectory.csv", trajectory_csv(m, r.scenario.t0));
      write_file(md / "trajectory.tum", trajectory_tum(m));
      write_file(md / "errors.csv", errors_csv(ev, r.scenario.t0));
      if (!m.updates.empty()) write_file(md / "updates.csv", updates_csv(m, r.scenario.t0));
    }
    summary["methods"] = methods;
    write_file(tmp / "summary.json", summary.dump(2) + "\n");
    write_file(tmp / "table.txt", format_table(plan, r, idx, "rmse") + "\n" + format_table(plan, r, idx, "mean") + "\n" +
                                      format_table(plan, r, idx, "max"));
    for (const auto& f : extras.files) write_file(tmp / f.first, f.second);
    if (extras.before_commit) extras.before_commit(tmp.string());
    // Swap into place: the previous result survives until the new one is complete.
    const bool had_old = fs::exists(final_dir);
    if (had_old) {
      fs::remove_all(old, ec);
      fs::rename(final_dir, old, ec);
      if (ec) throw RuntimeError("cannot replace the output folder '" + final_dir.string() + "': " + ec.message());
    }
    fs::rename(tmp, final_dir, ec);
    if (ec) {
      if (had_old) fs::rename(old, final_dir);
      throw RuntimeError("cannot move the output into '" + final_dir.string() + "': " + ec.message());
    }
    if (had_old) fs::remove_all(old, ec);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace slvnav::engine
