// Runs one method on the recorded streams: the scheduler of docs/architecture.md. The INS is propagated exactly to
// each aiding measurement's time (the IMU interval is split there), the filter's time update runs before every
// measurement update and at least every time_update_interval_s, and every aiding epoch is recorded.
#include "covariance_check.hpp"
#include "plugin_call.hpp"
#include "stream_spool.hpp"

#include <slvnav/engine/params_check.hpp>
#include <slvnav/engine/runner.hpp>
#include <slvnav/earth_model.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cstdio>
#include <cmath>

namespace slvnav::engine {

bool interpolate_pose(const std::vector<PoseSample>& poses, Timestamp t, PoseSample& out) {
  if (poses.empty()) return false;
  auto time = [&](std::size_t i) { return poses[i].t; };
  if (t < time(0) || t > time(poses.size() - 1)) return false;
  std::size_t lo = 0, hi = poses.size() - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (time(mid) <= t ? lo : hi) = mid;
  }
  if (hi == lo) {
    out = poses[lo];
    return true;
  }
  out = interpolate_between(poses[lo], poses[hi], t);
  return true;
}

PoseSample interpolate_between(const PoseSample& a, const PoseSample& b, Timestamp t) {
  if (a.t == t) return a;
  if (b.t == t) return b;
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  PoseSample out = a;
  out.t = t;
  out.C_bw = interpolate_rotation(a.C_bw, b.C_bw, s);
  out.p_w = a.p_w + s * (b.p_w - a.p_w);
  out.v_w = a.v_w + s * (b.v_w - a.v_w);
  out.omega_b = a.omega_b + s * (b.omega_b - a.omega_b);
  out.f_b = a.f_b + s * (b.f_b - a.f_b);
  out.bias_gyro = a.bias_gyro + s * (b.bias_gyro - a.bias_gyro);
  out.bias_accel = a.bias_accel + s * (b.bias_accel - a.bias_accel);
  out.flags = a.flags & b.flags;
  return out;
}

namespace {

ImuSample interpolate_imu(const ImuSample& a, const ImuSample& b, Timestamp t) {
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  return ImuSample{t, a.gyro + s * (b.gyro - a.gyro), a.accel + s * (b.accel - a.accel)};
}

/// Velocity of a pose stream without velocities, by central difference over about +-0.05 s (t itself on a side
/// where the stream ends).
Vec3 velocity_from_positions(const Stream& poses, Timestamp t) {
  PoseInterpolator at(poses);
  PoseSample a, b;
  const Timestamp h = from_seconds(0.05);
  Timestamp ta = t - h, tb = t + h;
  if (!at.at(ta, a) && !at.at(ta = t, a)) return Vec3::Zero();
  if (!at.at(tb, b) && !at.at(tb = t, b)) return Vec3::Zero();
  if (tb == ta) return Vec3::Zero();
  return (b.p_w - a.p_w) / to_seconds(tb - ta);
}

struct Aiding {
  std::shared_ptr<MeasurementModel> model;
  const PluginType* type = nullptr;  ///< the model's type (plugin_call() names it to the supervisor)
  const AidingSpec* spec = nullptr;
  std::unique_ptr<StreamReader> reader;  ///< at the entry's next epoch (outages skipped), or done
  Timestamp latency = 0;
  std::string label;
  Timestamp last_epoch = -1;  ///< time of the previous epoch of this entry (-1: none yet)
};

/// A gap between aiding epochs longer than this is warned as what it is: no usable data, dead reckoning.
constexpr Timestamp kAidingGapWarning = 10 * kNanosPerSecond;

/// An aiding epoch: the sample at the entry's reader, at its time less the latency.
struct Event {
  Timestamp t;
  int aiding;
};

class MethodRun {
 public:
  MethodRun(const RunPlan& plan, const MethodSpec& spec, const ScenarioData& data, const PluginRegistry& registry,
            std::atomic<double>* progress, RowSink* sink)
      : plan_(plan), spec_(spec), data_(data), registry_(registry), progress_(progress), sink_(sink),
        reporter_(result_.report) {
    result_.name = spec.name;
  }

  /// The start only (check_method_start): run() stops after the initialisation.
  void start_only() { start_only_ = true; }

  MethodResult run() {
    if (spec_.kind == MethodSpec::Kind::kPoseChannel) {
      score_pose_channel();
    } else {
      try {
        run_inertial();
      } catch (...) {
        stop_all();
        throw;
      }
      stop_all();
    }
    if (progress_) *progress_ = 1.0;
    return std::move(result_);
  }

 private:
  void score_pose_channel() {
    for (StreamReader r(data_.stream(spec_.pose_channel)); !r.done(); r.next())
      put(trajectory_point(r.get<PoseSample>()));
  }

  /// A row to the sink, or kept in the result.
  void put(const TrajectoryPoint& tp) {
    ++result_.points;
    if (sink_ != nullptr) sink_->point(tp);
    else result_.trajectory.push_back(tp);
  }
  void put(UpdateRecord&& rec) {
    UpdateTally& tally = result_.tally;
    ++tally.epochs;
    tally.formed += rec.formed ? 1 : 0;
    if (rec.result.accepted) {
      ++tally.accepted;
      tally.nis_sum_accepted += rec.result.nis;
    }
    if (sink_ != nullptr) sink_->update(rec);
    else result_.updates.push_back(std::move(rec));
  }

  RunContext context(const std::string& node) {
    return RunContext{node, derive_seed(plan_.seed, spec_.name + "/" + node), 0, plan_.config_dir, &reporter_};
  }

  void start_plugin(Plugin& p, const PluginType* type, const Params& params, const std::string& label,
                    bool transitions_used = true) {
    check_status(label, "configure", plugin_call(type, label, "configure", [&] { return p.configure(params); }));
    RunContext ctx = context(label);
    ctx.transitions_used = transitions_used;
    check_status(label, "start", plugin_call(type, label, "start", [&] { return p.start(ctx); }));
    started_.push_back(Started{&p, type, label});
  }

  void stop_all() {
    for (auto it = started_.rbegin(); it != started_.rend(); ++it) {
      try {
        const PluginCallScope scope(it->type != nullptr ? it->type->identity : -1, it->label, "stop");
        it->plugin->stop();
      } catch (...) {
      }
    }
    started_.clear();
  }

  NavState initial_state(Timestamp t_init) {
    const InitialStateSpec& init = spec_.initial;
    PoseSample truth;
    Vec3 v_true = Vec3::Zero();
    if (init.explicit_state) {
      truth.C_bw = init.C_bw;
      truth.p_w = init.p_w;
      v_true = init.v_w;
    } else {
      const Stream& ref = data_.stream(init.from);
      if (!PoseInterpolator(ref).at(t_init, truth))
        throw RuntimeError(spec_.name + ": initial_state: no pose on '" + plan_.channel_name(init.from) +
                           "' at the first IMU time");
      v_true = truth.has(PoseSample::kHasVelocity) ? truth.v_w : velocity_from_positions(ref, t_init);
    }
    NavState x0;
    x0.t = t_init;
    x0.C_bw = so3_exp(init.attitude_error) * truth.C_bw;  // C_est = (I + [phi x]) C_true to first order
    x0.v_w = v_true + init.velocity_error;
    x0.p_w = truth.p_w + init.position_error;
    if (init.bias_from_reference) {
      if (!truth.has(PoseSample::kHasBias))
        throw RuntimeError(spec_.name + ": initial_state.bias is 'reference', but '" + plan_.channel_name(init.from) +
                           "' carries no IMU biases (give them with bias: given, gyro_bias_rad_s and "
                           "accel_bias_m_s2, or use bias: rest on a log that starts at rest)");
      x0.bias_gyro = truth.bias_gyro;
      x0.bias_accel = truth.bias_accel;
    } else if (init.bias_given) {
      x0.bias_gyro = init.gyro_bias;
      x0.bias_accel = init.accel_bias;
    }
    return x0;
  }

  /// Detects the rest segment on the IMU samples from i0 and measures it (rest_init.hpp), or refuses the method.
  /// The samples are copied in growing prefixes: the detection reads the stream from its start and stops at the
  /// rest's end, so a prefix that holds the whole rest gives the same result as the whole stream.
  void find_rest(const Stream& imu, std::size_t i0) {
    const InitialStateSpec& init = spec_.initial;
    StreamReader r(imu);
    while (r.index() < i0) r.next();
    std::vector<ImuSample> prefix;
    RestSegment seg;
    for (std::size_t take = 4096;; take *= 2) {
      for (; prefix.size() < take && !r.done(); r.next()) prefix.push_back(r.get<ImuSample>());
      seg = detect_rest(prefix, init.rest);
      if (r.done() || seg.ended_by != "end_of_data") break;
    }
    if (!seg.found) {
      std::string uses;
      if (init.bias_from_rest) uses += "bias: rest";
      if (init.roll_pitch_from_rest) uses += std::string(uses.empty() ? "" : ", ") + "roll_pitch: rest";
      if (init.imu_noise_from_rest) uses += std::string(uses.empty() ? "" : ", ") + "imu_noise: rest";
      char at[64];
      std::snprintf(at, sizeof at, "%.3f s", to_seconds(prefix.front().t - data_.t0));
      throw RuntimeError(spec_.name + ": initial_state (" + uses + "): no rest segment at the start of the IMU "
                         "channel '" + plan_.channel_name(spec_.imu) + "' (from t = " + at + "): " + seg.why +
                         ". Relax initial_state.rest (gyro_threshold_deg_s, accel_threshold_m_s2, window_s, "
                         "min_duration_s) if the vehicle was at rest, or, for a moving start, take the initial state "
                         "from the pose source: roll_pitch: pose, bias: reference (or zero), imu_noise: propagator");
    }
    RestInitReport rep;
    rep.segment = seg;
    rep.stats = rest_statistics(prefix, seg, init.rest.window_s);
    rep.gravity_from_rest = init.gravity_from_rest;
    rep.noise_inflation = init.noise_inflation;
    rest_ = std::move(rep);
  }

  /// imu_noise: rest and rest.gravity: rest hand the rest's values to the propagator through its declared
  /// parameters (graph.cpp checked that they are declared), in SI like every Params value, within their ranges.
  void override_propagator_params(Params& params) {
    const PluginType& type = *spec_.propagator;
    auto set_real = [&](const char* name, double si) {
      for (std::size_t i = 0; i < type.param_count(); ++i) {
        const ParamSpec& ps = type.params()[i];
        if (std::string(ps.name) != name) continue;
        double factor = 1.0;
        unit_to_si(ps.unit ? ps.unit : "", factor);
        const double v = si / factor;  // in the YAML unit, where the bounds are declared
        if (!within_bounds(ps, v)) {
          char buf[96];
          std::snprintf(buf, sizeof buf, "%.6g", v);
          throw RuntimeError(spec_.name + ": initial_state: " + param_key(ps) + " = " + buf +
                             " from the rest segment is outside the propagator's declaration: " +
                             bounds_text(ps, param_key(ps)));
        }
        params.set(name, si);
        return;
      }
      throw RuntimeError(spec_.name + ": initial_state: propagator type '" + type.type_name + "' declares no '" + name + "'");
    };
    RestInitReport& rep = *rest_;
    if (spec_.initial.imu_noise_from_rest) {
      rep.noise_applied = true;
      rep.gyro_arw = isotropic_density(rep.stats.gyro_density) * rep.noise_inflation;
      rep.accel_white = isotropic_density(rep.stats.accel_density) * rep.noise_inflation;
      set_real("gyro_arw", rep.gyro_arw);
      set_real("accel_white", rep.accel_white);
    }
    if (spec_.initial.gravity_from_rest) {
      // graph.cpp checked that `gravity` is a declared choice with the word `constant`.
      for (std::size_t i = 0; i < type.param_count(); ++i) {
        const ParamSpec& ps = type.params()[i];
        if (std::string(ps.name) == "gravity" && ps.choices != nullptr)
          params.set("gravity", ChoiceValue{choice_index(ps.choices, "constant"), "constant"});
      }
      set_real("gravity_constant", rep.stats.mean_accel.norm());
    }
  }

  /// The rest initialisation's inputs from the pose-based x0 and the propagator's parameters, read by name: its
  /// Earth rate (`earth_rate`, `latitude`), gravity (`gravity`, `gravity_constant`, `latitude`,
  /// `reference_height`, as slvnav::earth::normal_gravity at the start height) and up direction (`gravity_tilt`).
  RestInitInputs rest_inputs(const NavState& x0, const Params& prop) const {
    const InitialStateSpec& init = spec_.initial;
    RestInitInputs in;
    in.level = init.roll_pitch_from_rest;
    in.estimate_bias = init.bias_from_rest;
    in.C_bw_pose = x0.C_bw;
    in.bias_gyro = x0.bias_gyro;
    in.bias_accel = x0.bias_accel;
    auto real_or = [&](const char* name, double fallback) {
      return prop.has(name) && std::holds_alternative<double>(prop.values().at(name)) ? prop.real(name) : fallback;
    };
    const double lat = real_or("latitude", 0.0);
    if (prop.has("earth_rate") && std::holds_alternative<bool>(prop.values().at("earth_rate")) &&
        prop.boolean("earth_rate") && prop.has("latitude"))
      in.earth_rate_w = earth::rotation_rate_enu(lat);
    const bool constant = prop.has("gravity") && std::holds_alternative<ChoiceValue>(prop.values().at("gravity")) &&
                          prop.text("gravity") == "constant";
    if (constant || !prop.has("latitude"))
      in.gravity = real_or("gravity_constant", earth::kStandardGravity);
    else
      in.gravity = earth::normal_gravity(lat, real_or("reference_height", 0.0) + x0.p_w.z());
    if (prop.has("gravity_tilt") && std::holds_alternative<std::vector<double>>(prop.values().at("gravity_tilt")) &&
        prop.reals("gravity_tilt").size() == 2) {
      const std::vector<double>& tilt = prop.reals("gravity_tilt");
      in.up_w = Vec3(std::tan(tilt[0]), std::tan(tilt[1]), 1.0).normalized();
    }
    return in;
  }

  /// Puts the rest's covariance into P0 (rest_init.cpp derives it): [phi, nabla] with their cross terms when roll
  /// and pitch or the biases come from the rest; [eps_b, eps_r] such that their sum has the mean rate's standard
  /// error when the gyro bias does (below). Records it all.
  void rest_covariance(RestInitInputs in, ErrorMatrix& P0) {
    RestInitReport& rep = *rest_;
    const InitialStateSpec& init = spec_.initial;
    in.P_att = P0.block<3, 3>(err::kAtt, err::kAtt);
    in.P_accel_bias = P0.block<3, 3>(err::kAccelMarkov, err::kAccelMarkov);
    rep.result = rest_initialise(rep.stats, in);
    rep.gravity = init.gravity_from_rest ? rep.stats.mean_accel.norm() : in.gravity;
    if (init.roll_pitch_from_rest || init.bias_from_rest) {
      const int idx[2] = {err::kAtt, err::kAccelMarkov};
      for (int a : idx) {
        P0.middleRows<3>(a).setZero();
        P0.middleCols<3>(a).setZero();
      }
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c) P0.block<3, 3>(idx[r], idx[c]) = rep.result.P_att_accel.block<3, 3>(3 * r, 3 * c);
    }
    if (init.bias_from_rest) {
      // The rest measured the sum eps_b + eps_r (to P_gyro_bias). The Markov part keeps its stationary prior P_r and
      // the constant part is the sum less it: P(eps_b) = P_gyro_bias + P_r, P(eps_b, eps_r) = -P_r, so that the
      // sum's variance is P_gyro_bias and P0 stays positive definite.
      const Mat3 P_r = P0.block<3, 3>(err::kGyroMarkov, err::kGyroMarkov);
      for (int a : {err::kGyroBias, err::kGyroMarkov}) {
        P0.middleRows<3>(a).setZero();
        P0.middleCols<3>(a).setZero();
      }
      P0.block<3, 3>(err::kGyroBias, err::kGyroBias) = rep.result.P_gyro_bias + P_r;
      P0.block<3, 3>(err::kGyroMarkov, err::kGyroMarkov) = P_r;
      P0.block<3, 3>(err::kGyroBias, err::kGyroMarkov) = -P_r;
      P0.block<3, 3>(err::kGyroMarkov, err::kGyroBias) = -P_r;
    }
    const ErrorVector d = P0.diagonal().cwiseMax(0.0).cwiseSqrt();
    rep.p0_sigma_attitude = d.segment<3>(err::kAtt);
    // The compensated gyro bias is eps_b + eps_r: its sigma includes their covariance.
    const Mat3 P_sum = P0.block<3, 3>(err::kGyroBias, err::kGyroBias) + P0.block<3, 3>(err::kGyroMarkov, err::kGyroMarkov) +
                       P0.block<3, 3>(err::kGyroBias, err::kGyroMarkov) + P0.block<3, 3>(err::kGyroMarkov, err::kGyroBias);
    rep.p0_sigma_gyro_bias = P_sum.diagonal().cwiseMax(0.0).cwiseSqrt();
    rep.p0_sigma_accel_bias = d.segment<3>(err::kAccelMarkov);
  }

  void record(const NavState& x) {
    TrajectoryPoint tp;
    tp.t = x.t;
    tp.C_bw = x.C_bw;
    tp.p_w = x.p_w;
    tp.v_w = x.v_w;
    if (filter_) {
      if (covariance_unchecked_) check_covariance("at an output point");
      const ErrorMatrix& P = filter_->covariance();
      tp.has_covariance = true;
      tp.P_att = P.block<3, 3>(err::kAtt, err::kAtt);
      tp.P_pos = P.block<3, 3>(err::kPos, err::kPos);
    }
    put(tp);
  }

  /// Ours, for any filter: what the filter holds must be a covariance: finite, symmetric to rounding (1e-9 of its
  /// largest variance: a third-party filter need not symmetrise) and positive definite, judged on the correlation
  /// matrix (P scaled by its standard deviations) so that variances 1e-12 rad^2/s^2 beside 1 m^2 do not fail the
  /// Cholesky test by rounding. Checked at every output point and after every accepted update; a failure is counted
  /// (covariance_not_positive_definite) and warned once with its time, and the run goes on, so that the outputs
  /// show what the filter did. The fault soak asserts that no shipped filter trips it. An output point checks only
  /// a covariance that a filter call may have changed since the last check (one Cholesky per change, not per row).
  void check_covariance(const char* where) {
    covariance_unchecked_ = false;
    if (covariance_is_positive_definite(filter_->covariance())) return;
    if (!covariance_warned_) {
      char buf[96];
      std::snprintf(buf, sizeof buf, " at t = %.3f s", to_seconds(propagator_->state().t - data_.t0));
      reporter_.warn("the filter's covariance is not a covariance (non-finite, asymmetric or not positive definite) " +
                     std::string(where) + buf + "; counted as covariance_not_positive_definite");
      covariance_warned_ = true;
    }
    reporter_.count("covariance_not_positive_definite");
  }

  void check_finite(const NavState& x, const char* after) {
    if (x.C_bw.allFinite() && x.v_w.allFinite() && x.p_w.allFinite() && x.bias_gyro.allFinite() &&
        x.bias_accel.allFinite())
      return;
    throw RuntimeError(spec_.name + ": the navigation state became non-finite after " + after + " at t=" +
                       std::to_string(to_seconds(x.t - data_.t0)) + " s");
  }

  void time_update() {
    const ErrorTransition tr = plugin_call(spec_.propagator, spec_.name, "take_transition", [&] { return propagator_->take_transition(); });
    plugin_call(spec_.filter, spec_.name, "predict", [&] { filter_->predict(tr); });
    covariance_unchecked_ = true;
  }

  void aiding_epoch(const Event& e) {
    Aiding& a = aiding_[static_cast<std::size_t>(e.aiding)];
    const Timestamp since = a.last_epoch < 0 ? data_.t0 : a.last_epoch;
    if (e.t - since > kAidingGapWarning) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "no usable data from t = %.2f s to %.2f s (%.1f s, dead reckoning): ",
                    to_seconds(since - data_.t0), to_seconds(e.t - data_.t0), to_seconds(e.t - since));
      reporter_.warn(buf + a.label);
      reporter_.count("aiding_gaps_over_10s");
    }
    a.last_epoch = e.t;
    const Sample& sample = a.reader->sample();
    UpdateRecord rec;
    rec.t = e.t;
    rec.aiding = e.aiding;
    if (propagator_->state().t > last_time_update_) {
      time_update();
      last_time_update_ = propagator_->state().t;
    }
    if (filter_) {
      plugin_call(a.type, a.label, "prior_covariance", [&] { a.model->prior_covariance(filter_->covariance()); });
    }
    Linearization lin;
    const Outcome formed_as =
        plugin_call(a.type, a.label, "linearize", [&] { return a.model->linearize(sample, propagator_->state(), lin); });
    const bool formed = formed_as == Outcome::kOk;
    rec.formed = formed;
    if (formed) {
      // dim = 0 is valid only as a clone request (a model starting a chain of relative measurements).
      const bool dim_ok = (lin.dim >= 1 && lin.dim <= kMaxMeasDim) || (lin.dim == 0 && lin.clone_after_update);
      if (!dim_ok || !lin.z.allFinite() || !lin.H.allFinite() || !lin.R.allFinite()) {
        reporter_.count("epochs_invalid_linearization");
        rec.reason = outcome_name(Outcome::kInvalidLinearization);
        rec.formed = false;
      } else {
        lin.source = e.aiding;
        if (lin.dim > 0) {  // the last formed update's nominal sigmas (clone requests have none)
          const std::size_t entry = static_cast<std::size_t>(e.aiding), dim = static_cast<std::size_t>(lin.dim);
          std::vector<double>& nominal = result_.nominal_noise_sigma[entry];
          std::vector<std::string>& units = result_.nominal_noise_units[entry];
          nominal.resize(dim);
          units.resize(dim);
          for (std::size_t i = 0; i < dim; ++i) {
            nominal[i] = std::sqrt(lin.R(static_cast<int>(i), static_cast<int>(i)));
            const char* unit = lin.row_units != nullptr ? lin.row_units[i] : nullptr;
            units[i] = unit != nullptr ? unit : "undeclared";
          }
        }
        ErrorVector dx = ErrorVector::Zero();
        rec.result = plugin_call(spec_.filter, spec_.name, "update", [&] { return filter_->update(lin, dx); });
        covariance_unchecked_ = true;
        if (lin.dim == 0) {
          // A clone request only: no measurement was formed, so it counts neither as accepted nor as rejected.
          rec.formed = false;
          rec.reason = outcome_name(Outcome::kCloneOnly);
          reporter_.count("epochs_clone_only");
        } else if (rec.result.accepted) {
          plugin_call(spec_.propagator, spec_.name, "correct", [&] { propagator_->correct(dx); });
          check_finite(propagator_->state(), "a measurement update");
          check_covariance("after a measurement update");
          reporter_.count("epochs_accepted");
        } else {
          rec.reason = outcome_name(rec.result.outcome == Outcome::kOk ? Outcome::kRejected : rec.result.outcome);
          reporter_.count(std::string("epochs_rejected_") + rec.reason);
        }
      }
    } else {
      rec.reason = outcome_name(formed_as);
      reporter_.count(std::string("epochs_not_formed_") + rec.reason);
    }
    plugin_call(a.type, a.label, "on_corrected", [&] { a.model->on_corrected(sample, propagator_->state(), rec.result); });
    rec.model_state = plugin_call(a.type, a.label, "state_label", [&] { return a.model->state_label(); });
    if (rec.model_state == nullptr) rec.model_state = "";
    put(std::move(rec));
  }

  /// Moves the entry's reader past the samples whose epoch falls in one of its outages (counted).
  void skip_outages(Aiding& a) {
    for (; !a.reader->done(); a.reader->next()) {
      const double since_start = to_seconds(a.reader->time() - a.latency - data_.t0);
      const auto& outages = a.spec->outages_s;
      const bool in_outage = std::any_of(outages.begin(), outages.end(), [&](const auto& o) {
        return since_start >= o.first && since_start < o.second;
      });
      if (!in_outage) return;
      reporter_.count("epochs_in_outage");
    }
  }

  /// The earliest pending aiding epoch over the entries, ties to the lower entry (each entry's epochs come in time
  /// order: its stream's times grow strictly and its latency is one constant). False when none is left.
  bool next_event(Event& e) const {
    bool any = false;
    for (std::size_t k = 0; k < aiding_.size(); ++k) {
      const Aiding& a = aiding_[k];
      if (a.reader->done()) continue;
      const Timestamp t = a.reader->time() - a.latency;
      if (!any || t < e.t) e = Event{t, static_cast<int>(k)};
      any = true;
    }
    return any;
  }

  /// Past epoch e: its entry's reader to the next epoch outside an outage.
  void consume_event(const Event& e) {
    Aiding& a = aiding_[static_cast<std::size_t>(e.aiding)];
    a.reader->next();
    skip_outages(a);
  }

  void run_inertial() {
    const Stream& imu_stream = data_.stream(spec_.imu);
    if (imu_stream.size() < 2) throw RuntimeError(spec_.name + ": the IMU channel '" + plan_.channel_name(spec_.imu) + "' has fewer than two samples");
    // Start at the first IMU sample covered by the initial-state channel (or the first one, for an explicit state).
    StreamReader imu(imu_stream);
    if (!spec_.initial.explicit_state) {
      const Stream& ref = data_.stream(spec_.initial.from);
      if (ref.empty()) throw RuntimeError(spec_.name + ": the initial-state channel '" + plan_.channel_name(spec_.initial.from) + "' is empty");
      while (!imu.done() && imu.time() < ref.first_time()) imu.next();
    }
    const std::size_t i0 = imu.index();
    if (i0 + 1 >= imu_stream.size()) throw RuntimeError(spec_.name + ": no IMU samples inside the span of '" + plan_.channel_name(spec_.initial.from) + "'");
    if (i0 > 0) reporter_.count("imu_samples_before_initial_state", static_cast<std::int64_t>(i0));

    // A rest segment at the start (initial_state: bias / roll_pitch / imu_noise: rest) is found and measured before
    // the propagator starts, because imu_noise: rest and rest.gravity: rest change its parameters.
    if (spec_.initial.uses_rest()) find_rest(imu_stream, i0);
    Params propagator_params = spec_.propagator_params;
    if (rest_) override_propagator_params(propagator_params);

    propagator_ = registry_.create_as<Propagator>(*spec_.propagator, spec_.name + " propagator");
    // Without a filter nothing takes the error-state transition: the propagator may skip its Q_d.
    start_plugin(*propagator_, spec_.propagator, propagator_params, spec_.name + " propagator", spec_.filter != nullptr);
    NavState x0 = initial_state(imu.time());
    RestInitInputs rest_in;
    if (rest_) {
      rest_in = rest_inputs(x0, propagator_params);
      const RestInitResult est = rest_initialise(rest_->stats, rest_in);  // the estimates need no covariance
      x0.C_bw = est.C_bw;
      x0.bias_gyro = est.bias_gyro;
      x0.bias_accel = est.bias_accel;
    }
    check_status(spec_.name, "initialize", plugin_call(spec_.propagator, spec_.name, "initialize", [&] { return propagator_->initialize(x0); }));
    if (spec_.filter || rest_) {
      ErrorMatrix P0 = plugin_call(spec_.propagator, spec_.name, "initial_covariance", [&] { return propagator_->initial_covariance(); });
      if (rest_) rest_covariance(rest_in, P0);
      if (spec_.filter) {
        filter_ = registry_.create_as<Filter>(*spec_.filter, spec_.name + " filter");
        start_plugin(*filter_, spec_.filter, spec_.filter_params, spec_.name + " filter");
        check_status(spec_.name, "filter initialize", plugin_call(spec_.filter, spec_.name, "filter initialize", [&] { return filter_->initialize(P0); }));
      }
    }
    if (rest_) result_.rest_init = std::move(*rest_);
    if (start_only_) return;
    result_.nominal_noise_sigma.resize(spec_.aiding.size());
    result_.nominal_noise_units.resize(spec_.aiding.size());
    for (std::size_t k = 0; k < spec_.aiding.size(); ++k) {
      const AidingSpec& as = spec_.aiding[k];
      Aiding a;
      a.label = spec_.name + " aiding[" + std::to_string(k) + "] (" + as.channel_name + ")";
      a.model = registry_.create_as<MeasurementModel>(*as.model, a.label);
      a.type = as.model;
      start_plugin(*a.model, as.model, as.model_params, a.label);
      a.spec = &as;
      a.reader = std::make_unique<StreamReader>(data_.stream(as.channel));
      a.latency = from_seconds(as.latency_s);
      skip_outages(a);
      aiding_.push_back(std::move(a));
    }
    const Timestamp period = plan_.output_rate_hz > 0 ? from_seconds(1.0 / plan_.output_rate_hz) : 0;
    Timestamp next_output = x0.t;
    last_time_update_ = x0.t;
    const Timestamp tu_interval = from_seconds(spec_.time_update_interval_s);
    std::int64_t before_start = 0;
    for (Event e{}; next_event(e) && e.t <= x0.t; consume_event(e)) ++before_start;  // before the first state: nothing to update
    if (before_start > 0) reporter_.count("aiding_before_start", before_start);
    auto maybe_record = [&](const NavState& x) {
      if (x.t >= next_output) {
        record(x);
        next_output = period > 0 ? next_output + period * ((x.t - next_output) / period + 1) : x.t + 1;
      }
    };
    maybe_record(propagator_->state());

    ImuSample cur = imu.get<ImuSample>();
    // One step of the scheduler: the aiding epochs up to next.t (each at its own time), the propagation to next,
    // the time update when its interval is due, the output row.
    auto advance_to = [&](const ImuSample& next) {
      for (Event e{}; next_event(e) && e.t <= next.t; consume_event(e)) {
        if (filter_) {
          if (e.t > cur.t) {
            const ImuSample mid = interpolate_imu(cur, next, e.t);
            plugin_call(spec_.propagator, spec_.name, "propagate", [&] { propagator_->propagate(cur, mid); });
            cur = mid;
          }
          aiding_epoch(e);
        }
      }
      if (next.t > cur.t) {
        plugin_call(spec_.propagator, spec_.name, "propagate", [&] { propagator_->propagate(cur, next); });
        cur = next;
      }
      const NavState& x = propagator_->state();
      if (filter_ && x.t - last_time_update_ >= tu_interval) {
        time_update();
        last_time_update_ = x.t;
      }
      maybe_record(x);
    };
    // limits.imu_gaps: split. A gap's samples are made on the line between the samples either side of it, one per
    // median step, so that the propagator's discretisation (first-order Phi, Q_d per step) and the filter's time
    // update see their usual step: one Phi = I + F T over a gap of T = seconds misses the growth of the position
    // error from the attitude and velocity errors that the steps integrate.
    const bool split = plan_.imu_gaps == RunPlan::ImuGapPolicy::kSplit;
    const Timestamp median = split ? median_step(imu_stream) : 0;
    const double gap_limit = plan_.imu_gap_factor * static_cast<double>(median);
    const std::size_t n = imu_stream.size();
    for (imu.next(); !imu.done(); imu.next()) {
      const std::size_t i = imu.index();
      const ImuSample& next = imu.get<ImuSample>();  // valid until imu.next()
      if (split && median > 0 && static_cast<double>(next.t - cur.t) > gap_limit) {
        const ImuSample before = cur;
        const Timestamp span = next.t - before.t;
        const Timestamp steps = (span + median - 1) / median;  // ceil: no step longer than the median
        const Timestamp whole = span / steps, rest = span % steps;  // span * k could overflow int64 on long gaps
        for (Timestamp k = 1; k < steps; ++k)
          advance_to(interpolate_imu(before, next, before.t + whole * k + rest * k / steps));
        reporter_.count("imu_gaps_split");
        reporter_.count("imu_gap_steps", static_cast<std::int64_t>(steps));
      }
      advance_to(next);
      if ((i & 1023) == 0) {
        check_finite(propagator_->state(), "propagation");
        if (progress_) *progress_ = static_cast<double>(i) / static_cast<double>(n);
      }
    }
    check_finite(propagator_->state(), "propagation");
    std::int64_t after_end = 0;
    for (Event e{}; next_event(e); consume_event(e)) ++after_end;
    if (after_end > 0) reporter_.count("aiding_after_end", after_end);
  }

  const RunPlan& plan_;
  const MethodSpec& spec_;
  const ScenarioData& data_;
  const PluginRegistry& registry_;
  std::atomic<double>* progress_;
  RowSink* sink_;
  MethodResult result_;
  EngineReporter reporter_;
  std::shared_ptr<Propagator> propagator_;
  std::shared_ptr<Filter> filter_;
  bool covariance_warned_ = false, covariance_unchecked_ = true;
  std::vector<Aiding> aiding_;
  struct Started {
    Plugin* plugin;
    const PluginType* type;
    std::string label;
  };
  std::vector<Started> started_;
  Timestamp last_time_update_ = 0;
  std::optional<RestInitReport> rest_;  ///< between find_rest() and the end of the initialisation
  bool start_only_ = false;
};

}  // namespace

TrajectoryPoint trajectory_point(const PoseSample& p) {
  TrajectoryPoint tp;
  tp.t = p.t;
  tp.C_bw = p.C_bw;
  tp.p_w = p.p_w;
  if (p.has(PoseSample::kHasVelocity)) tp.v_w = p.v_w;
  return tp;
}

std::vector<TrajectoryPoint> trajectory_of(const Stream& poses) {
  std::vector<TrajectoryPoint> out;
  out.reserve(poses.size());
  for (StreamReader r(poses); !r.done(); r.next()) out.push_back(trajectory_point(r.get<PoseSample>()));
  return out;
}

MethodResult run_method(const RunPlan& plan, const MethodSpec& method, const ScenarioData& data,
                        const PluginRegistry& registry, std::atomic<double>* progress, RowSink* sink) {
  return MethodRun(plan, method, data, registry, progress, sink).run();
}

void check_method_start(const RunPlan& plan, const MethodSpec& method, const ScenarioData& data,
                        const PluginRegistry& registry) {
  MethodRun run(plan, method, data, registry, nullptr, nullptr);
  run.start_only();
  run.run();
}

}  // namespace slvnav::engine
