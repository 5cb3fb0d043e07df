// Helpers for the pose_aiding tests: Params in SI as the engine would hand them, an Emitter and a Reporter that
// record, and a pose stream to degrade.
#pragma once

#include <slvnav_pose_aiding/absolute_pose.hpp>
#include <slvnav_pose_aiding/pose_degrader.hpp>

#include <map>
#include <string>
#include <vector>

namespace slvnav::pose_aiding::test {

/// pose_degrader's Params with its declared defaults in SI (no noise, no selection, no dropouts, no latency).
inline Params degrader_params() {
  Params p;
  p.set("attitude_noise", std::vector<double>{0, 0, 0});
  p.set("position_noise", std::vector<double>{0, 0, 0});
  p.set("decimation", std::int64_t{1});
  p.set("rate", 0.0);
  p.set("dropout_probability", 0.0);
  p.set("latency", 0.0);
  return p;  // dropout_windows is optional: no value unless given
}

/// absolute_pose's Params in SI: sigmas in deg and mm converted to rad and m.
inline Params model_params(const Vec3& attitude_sigma_deg, const Vec3& position_sigma_mm, const std::string& rows = "pose") {
  Params p;
  const Vec3 a = attitude_sigma_deg * kDegToRad, q = position_sigma_mm * 1e-3;
  p.set("attitude_sigma", std::vector<double>{a.x(), a.y(), a.z()});
  p.set("position_sigma", std::vector<double>{q.x(), q.y(), q.z()});
  p.set("rows", rows);
  return p;
}

struct RecordingEmitter final : Emitter {
  std::vector<PoseSample> out;
  void emit(int port, Sample sample) override {
    if (port == 0) out.push_back(std::get<PoseSample>(sample));
  }
};

struct RecordingReporter final : Reporter {
  std::vector<std::string> warnings;
  std::map<std::string, std::int64_t> counts;
  void warn(const std::string& m) override { warnings.push_back(m); }
  void count(const std::string& what, std::int64_t n) override { counts[what] += n; }
};

/// `n` poses at `period_ns`, starting at t0, with an optional per-sample time offset (jitter); the attitude turns
/// and the position moves so that every sample is distinct; velocity and biases are set and flagged, as vicon2gt's.
inline std::vector<PoseSample> pose_stream(int n, Timestamp period_ns, Timestamp t0 = 1'000'000'000,
                                           const std::vector<Timestamp>& jitter = {}) {
  std::vector<PoseSample> v;
  for (int i = 0; i < n; ++i) {
    PoseSample s;
    s.t = t0 + i * period_ns + (jitter.empty() ? 0 : jitter[static_cast<std::size_t>(i) % jitter.size()]);
    const double a = 1e-3 * i;
    s.C_bw = dcm_from_euler(0.3 + a, -0.2, 1.0 + 2 * a);
    s.p_w = Vec3(0.1 * a, -0.2 * a, 1.0 + 0.05 * a);
    s.v_w = Vec3(1, 2, 3);
    s.bias_gyro = Vec3(0.01, 0.02, 0.03);
    s.bias_accel = Vec3(0.1, 0.2, 0.3);
    s.flags = PoseSample::kHasVelocity | PoseSample::kHasBias;
    v.push_back(s);
  }
  return v;
}

/// Runs a configured degrader over `in` (started with `seed`) and returns what it emitted.
inline std::vector<PoseSample> degrade(const Params& p, const std::vector<PoseSample>& in, std::uint64_t seed = 1,
                                       RecordingReporter* reporter = nullptr, PoseDegraderCounters* counters = nullptr) {
  PoseDegrader d;
  const Status c = d.configure(p);
  if (!c.is_ok()) throw std::runtime_error(c.message());
  RecordingReporter local;
  RunContext ctx;
  ctx.node_name = "mocap_link";
  ctx.seed = seed;
  ctx.reporter = reporter ? reporter : &local;
  (void)d.start(ctx);
  RecordingEmitter e;
  for (const PoseSample& s : in) {
    const Status st = d.consume(0, s, e);
    if (!st.is_ok()) throw std::runtime_error(st.message());
  }
  (void)d.finish(e);
  if (counters) *counters = d.counters();
  return e.out;
}

}  // namespace slvnav::pose_aiding::test
