// slvnav pose_aiding: `pose_gyro_bridge`, a scenario node that puts poses of a sparse measured pose stream (20 Hz
// motion capture) at other times (a camera's 30 Hz frames) with the attitude bridged by the real gyro, never by an
// interpolation of the attitude: at 50 deg/s a 20 Hz stream's geodesic interpolation errs 0.05 deg RMS (0.2 deg
// max), 1-2 px at 1 m; the gyro bridge about 0.0075 deg (measured on V1_01, issue 10).
//
// Who calls what: the engine calls configure(), start(), then consume() for every sample of the inputs `imu` (port
// 0) and `pose` (port 1) merged in time order (ties: imu first), and finish(). For each pair of consecutive pose
// samples a, b and each output time t = n / rate_hz in (a.t, b.t] it emits one PoseSample on port `pose`:
//   attitude: C_f(t) = C_a Prod Exp(w dt) (forward from a) and C_b(t) = C_b Prod Exp(-w dt) (backward from b), the
//             body rate w the gyro minus the pose stream's gyro bias where it carries one (kHasBias), integrated
//             trapezoidally over the IMU samples (linear between them); the two are blended geodesically with
//             s = (t - a.t) / (b.t - a.t): what the gyro cannot explain (its bias and noise over the interval) is
//             spread linearly instead of appearing as a jump at b. C_bw maps body to world; body-frame rates.
//   position: cubic Hermite between a and b with their velocities where both carry one (kHasVelocity), else
//             linear.
// The output carries pose only (no velocity, biases or rates). Times with no pose sample on both sides are not
// emitted (a time exactly on the first pose is that pose); a pose interval without IMU samples falls back to the
// geodesic interpolation and is counted (`intervals_without_imu`) and warned, so that it is never silent.
#pragma once

#include <slvnav/counting_source.hpp>
#include <slvnav/plugin.hpp>

#include <cstdint>
#include <vector>

namespace slvnav::pose_aiding {

inline constexpr PortDecl kPoseGyroBridgeInputs[] = {{"imu", SampleKind::kImu}, {"pose", SampleKind::kPose}};
inline constexpr PortDecl kPoseGyroBridgeOutputs[] = {{"pose", SampleKind::kPose}};

inline constexpr ParamSpec kPoseGyroBridgeParams[] = {
    {"rate", ParamType::kReal, "hz", "30", 1e-3, 1e4, 0, nullptr, "output poses at t = n / rate"},
};

class PoseGyroBridge final : public CountingSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status consume(int input_port, const Sample& sample, Emitter& out) override;

  /// The bridged attitude at t in [a.t, b.t] from the IMU samples `imu` (sorted, covering the interval as far as
  /// they go); exposed for tests.
  static Mat3 bridge_attitude(const PoseSample& a, const PoseSample& b, const std::vector<ImuSample>& imu,
                              Timestamp t);

 private:
  void emit_interval(const PoseSample& a, const PoseSample& b, Emitter& out);
  void report_counters(Reporter& reporter) override;

  Timestamp period_ = 0;
  bool have_pose_ = false;
  PoseSample prev_;
  std::vector<ImuSample> imu_;  // IMU samples from the one before prev_.t on
  std::int64_t next_index_ = 0;
  std::int64_t emitted_ = 0, without_imu_ = 0;
};

}  // namespace slvnav::pose_aiding
