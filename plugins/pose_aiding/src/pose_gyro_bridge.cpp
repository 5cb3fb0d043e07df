// pose_gyro_bridge: poses between measured pose samples with the attitude bridged by the gyro (see the header).
#include <slvnav_pose_aiding/pose_gyro_bridge.hpp>

#include <slvnav/nav_math.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace slvnav::pose_aiding {
namespace {

Vec3 rate_at(const std::vector<ImuSample>& imu, std::size_t i, Timestamp t) {
  // Linear between samples i and i + 1 (held beyond the ends).
  if (i + 1 >= imu.size() || imu[i + 1].t == imu[i].t) return imu[i].gyro;
  const double s = std::clamp(static_cast<double>(t - imu[i].t) / static_cast<double>(imu[i + 1].t - imu[i].t), 0.0, 1.0);
  return imu[i].gyro + s * (imu[i + 1].gyro - imu[i].gyro);
}

/// The rotation of the body from t0 to t1 (t0 <= t1) by the gyro minus bias: Prod Exp(w dt), trapezoidal per piece.
Mat3 integrate(const std::vector<ImuSample>& imu, const Vec3& bias, Timestamp t0, Timestamp t1) {
  Mat3 R = Mat3::Identity();
  if (imu.empty() || t1 <= t0) return R;
  std::size_t i = 0;
  while (i + 1 < imu.size() && imu[i + 1].t <= t0) ++i;
  Timestamp t = t0;
  while (t < t1) {
    const Timestamp next = (i + 1 < imu.size() && imu[i + 1].t < t1 && imu[i + 1].t > t) ? imu[i + 1].t : t1;
    const Vec3 w = 0.5 * (rate_at(imu, i, t) + rate_at(imu, i, next)) - bias;
    R = R * so3_exp(w * to_seconds(next - t));
    t = next;
    if (i + 1 < imu.size() && imu[i + 1].t <= t) ++i;
  }
  return R;
}

}  // namespace

Status PoseGyroBridge::configure(const Params& params) {
  period_ = std::llround(1e9 / params.real("rate"));  // rate_hz <= 1e4 (declared): at least 1e5 ns
  return Status::ok();
}

Status PoseGyroBridge::start(const RunContext& context) {
  count_into(context.reporter);
  have_pose_ = false;
  imu_.clear();
  next_index_ = 0;
  emitted_ = without_imu_ = 0;
  return Status::ok();
}

Mat3 PoseGyroBridge::bridge_attitude(const PoseSample& a, const PoseSample& b, const std::vector<ImuSample>& imu,
                                     Timestamp t) {
  if (t <= a.t) return a.C_bw;
  if (t >= b.t) return b.C_bw;
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  if (imu.empty()) return interpolate_rotation(a.C_bw, b.C_bw, s);
  const Vec3 bias_a = (a.flags & PoseSample::kHasBias) ? a.bias_gyro : Vec3::Zero();
  const Vec3 bias_b = (b.flags & PoseSample::kHasBias) ? b.bias_gyro : Vec3::Zero();
  const Vec3 bias = 0.5 * (bias_a + bias_b);
  const Mat3 forward = a.C_bw * integrate(imu, bias, a.t, t);
  const Mat3 backward = b.C_bw * integrate(imu, bias, t, b.t).transpose();
  return orthonormalize(forward * so3_exp(s * so3_log(forward.transpose() * backward)));
}

void PoseGyroBridge::emit_interval(const PoseSample& a, const PoseSample& b, Emitter& out) {
  if (b.t <= a.t) return;
  // next_index_ is the first output time after a.t: set at the first pose, advanced below.
  bool counted = false;
  const double T = to_seconds(b.t - a.t);
  const bool hermite = (a.flags & PoseSample::kHasVelocity) && (b.flags & PoseSample::kHasVelocity);
  for (; next_index_ * period_ <= b.t; ++next_index_) {
    const Timestamp t = next_index_ * period_;
    if (imu_.empty() && !counted) {
      ++without_imu_;
      counted = true;
    }
    PoseSample p;
    p.t = t;
    p.C_bw = bridge_attitude(a, b, imu_, t);
    const double s = to_seconds(t - a.t) / T;
    if (hermite) {
      const double s2 = s * s, s3 = s2 * s;
      p.p_w = (2 * s3 - 3 * s2 + 1) * a.p_w + (s3 - 2 * s2 + s) * T * a.v_w + (-2 * s3 + 3 * s2) * b.p_w +
              (s3 - s2) * T * b.v_w;
    } else {
      p.p_w = a.p_w + s * (b.p_w - a.p_w);
    }
    out.emit(0, p);
    ++emitted_;
  }
}

Status PoseGyroBridge::consume(int input_port, const Sample& sample, Emitter& out) {
  if (input_port == 0) {
    const ImuSample* m = std::get_if<ImuSample>(&sample);
    if (m == nullptr) return Status::error("pose_gyro_bridge: input 'imu' expects IMU samples");
    imu_.push_back(*m);
    return Status::ok();
  }
  const PoseSample* p = std::get_if<PoseSample>(&sample);
  if (input_port != 1 || p == nullptr) return Status::error("pose_gyro_bridge: input 'pose' expects pose samples");
  if (!have_pose_) {
    have_pose_ = true;
    // Output times before the first pose have no pose on one side.
    const std::int64_t first = p->t >= 0 ? (p->t + period_ - 1) / period_ : -((-p->t) / period_);
    next_index_ = first;
    if (next_index_ * period_ == p->t) {  // a frame exactly on the first pose: the pose itself
      PoseSample q;
      q.t = p->t;
      q.C_bw = p->C_bw;
      q.p_w = p->p_w;
      out.emit(0, q);
      ++emitted_;
      ++next_index_;
    }
  } else {
    // The IMU samples of (prev_.t, p->t] are in (imu first at ties); drop the older ones but the last at or before
    // prev_.t, which the linear rate at prev_.t needs (in place: no allocation per pose sample).
    std::size_t keep = 0;
    while (keep + 1 < imu_.size() && imu_[keep + 1].t <= prev_.t) ++keep;
    imu_.erase(imu_.begin(), imu_.begin() + static_cast<std::ptrdiff_t>(keep));
    emit_interval(prev_, *p, out);
  }
  prev_ = *p;
  return Status::ok();
}

void PoseGyroBridge::report_counters(Reporter& reporter) {
  reporter.count("poses_emitted", emitted_);
  reporter.count("intervals_without_imu", without_imu_);
  if (without_imu_ > 0) {
    reporter.warn("pose_gyro_bridge: " + std::to_string(without_imu_) +
                    " pose intervals had no IMU samples; their attitudes are geodesic interpolations");
  }
}

}  // namespace slvnav::pose_aiding
