// Helpers for the pose_aiding tests: the YAML text of the nodes' parameters (the Params come from the SDK test
// kit, slvnav/testing.hpp, as the engine would hand them), and a pose stream to degrade.
#pragma once

#include <slvnav_pose_aiding/absolute_pose.hpp>
#include <slvnav_pose_aiding/pose_degrader.hpp>

#include <slvnav/testing.hpp>

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace slvnav::pose_aiding::test {

/// "[x, y, z]" with every digit of the doubles: a vector parameter's YAML text.
inline std::string yaml_list(const Vec3& v) {
  char text[96];
  std::snprintf(text, sizeof text, "[%.17g, %.17g, %.17g]", v.x(), v.y(), v.z());
  return text;
}

/// pose_degrader's Params for the YAML lines `yaml` (keys with their units), the declared defaults elsewhere: no
/// noise, no selection, no dropouts, no latency.
inline Params degrader_params(const std::string& yaml = "") {
  return slvnav::testing::params_from_yaml(kPoseDegraderParams, yaml);
}

/// absolute_pose's Params for sigmas in the YAML units (deg and mm), converted to SI by the engine's checker.
inline Params model_params(const Vec3& attitude_sigma_deg, const Vec3& position_sigma_mm,
                           const std::string& rows = "pose") {
  return slvnav::testing::params_from_yaml(kAbsolutePoseParams, "attitude_sigma_deg: " + yaml_list(attitude_sigma_deg) +
                                                                    "\nposition_sigma_mm: " +
                                                                    yaml_list(position_sigma_mm) + "\nrows: " + rows);
}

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

/// Runs a degrader configured with `p` over `in` (started with `seed`) the way the engine does and returns what it
/// emitted; the run's reporter and the node's counters go to `reporter` and `counters` when given.
inline std::vector<PoseSample> degrade(const Params& p, const std::vector<PoseSample>& in, std::uint64_t seed = 1,
                                       slvnav::testing::RecordingReporter* reporter = nullptr,
                                       PoseDegraderCounters* counters = nullptr) {
  PoseDegrader d;
  std::vector<std::pair<int, Sample>> inputs;
  for (const PoseSample& s : in) inputs.emplace_back(0, s);
  RunContext ctx;
  ctx.node_name = "mocap_link";
  ctx.seed = seed;
  const slvnav::testing::SourceRun run = slvnav::testing::run_source(d, p, inputs, ctx);
  if (!run.status.is_ok()) throw std::runtime_error(run.status.message());
  if (reporter) *reporter = run.reporter;
  if (counters) *counters = d.counters();
  return run.out.of<PoseSample>(0);
}

}  // namespace slvnav::pose_aiding::test
