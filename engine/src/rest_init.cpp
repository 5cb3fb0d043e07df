// Rest-segment detection, levelling, biases and noise densities (rest_init.hpp).
//
// P0 derivation (rest_initialise). Three independent errors enter: the pose source's attitude error phi_ref
// (world, covariance P_att), the accelerometer bias before the rest, nabla0 = b - b_prior (body, P_accel_bias), and
// the noise of the mean specific force n_f (body, diag(sem_accel^2)). With C = C_bw, G = [g_up x], g_up = g up_w,
// P_v = up_w up_w^T and P_h = I - P_v the vertical / horizontal projections in w, and the error conventions of
// nav_state.hpp
// (C_est = (I + [phi x]) C, residual bias nabla = b - b_hat):
//   * an attitude error phi changes the expected specific force by C^T G phi: C_est^T g_up = C^T (g_up + G phi);
//   * levelling makes C_est^T g_up parallel to the measured force less the prior bias, f - b_prior, whose error is
//     e = nabla0 + n_f; so G phi = P_h C e, i.e. phi_h = -(1/g) up_w x (C e) (phi_E = (C e)_N / g,
//     phi_N = -(C e)_E / g for up_w = z_w), and phi along up_w is the pose's (level_attitude rotates about a
//     horizontal axis only);
//   * the rest bias b_hat = f - C_est^T g_up gives nabla = C^T G phi - n_f. With levelling this is
//     C^T P_h C nabla0 - C^T P_v C n_f: the horizontal bias stays as unknown as before (it went into the tilt, with
//     which it is now fully correlated) and the vertical one is known to the noise of the mean. With the pose's
//     attitude it is C^T G phi_ref - n_f: the pose's tilt error times g, plus the noise.
// [phi, nabla] = J [phi_ref, nabla0, n_f], P = J blkdiag(P_att, P_accel_bias, N_f) J^T. The gyro bias residual is
// -n_omega (the Earth-rate term's attitude coupling, 15 deg/h times phi, is below 1e-8 rad/s and left out).
#include <slvnav/engine/rest_init.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace slvnav::engine {

namespace {

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

struct WindowSums {
  std::size_t first = 0;  ///< index of its first sample
  std::size_t n = 0;
  Vec3 gyro = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
  Vec3 mean_gyro() const { return gyro / static_cast<double>(n); }
  Vec3 mean_accel() const { return accel / static_cast<double>(n); }
};

}  // namespace

RestSegment detect_rest(const std::vector<ImuSample>& imu, const RestDetectionConfig& c) {
  RestSegment seg;
  const Timestamp w = from_seconds(c.window_s);
  if (imu.size() < 2 || w <= 0) {
    seg.why = "the IMU stream has " + std::to_string(imu.size()) + " samples";
    return seg;
  }
  const Timestamp t0 = imu.front().t;
  const std::size_t max_windows =
      c.max_duration_s > 0 ? static_cast<std::size_t>(std::floor(c.max_duration_s / c.window_s + 1e-9)) : SIZE_MAX;

  std::vector<WindowSums> accepted;
  Vec3 sum_means_gyro = Vec3::Zero(), sum_means_accel = Vec3::Zero();
  WindowSums cur;
  std::size_t j = 0;  // index of the window being filled
  seg.ended_by = "end_of_data";
  // Returns false when the rest ends at window `cur`.
  auto close_window = [&]() -> bool {
    if (cur.n < 2) {
      seg.ended_by = "imu_gap";
      seg.t_motion = t0 + static_cast<Timestamp>(j) * w;
      return false;
    }
    if (!accepted.empty()) {
      const double k = static_cast<double>(accepted.size());
      seg.gyro_change = (cur.mean_gyro() - sum_means_gyro / k).norm();
      seg.accel_change = (cur.mean_accel() - sum_means_accel / k).norm();
      if (seg.gyro_change > c.gyro_threshold || seg.accel_change > c.accel_threshold) {
        seg.ended_by = "motion";
        seg.t_motion = t0 + static_cast<Timestamp>(j) * w;
        return false;
      }
      seg.gyro_change_max_rest = std::max(seg.gyro_change_max_rest, seg.gyro_change);
      seg.accel_change_max_rest = std::max(seg.accel_change_max_rest, seg.accel_change);
    }
    accepted.push_back(cur);
    sum_means_gyro += cur.mean_gyro();
    sum_means_accel += cur.mean_accel();
    if (accepted.size() >= max_windows) {
      seg.ended_by = "max_duration";
      return false;
    }
    return true;
  };
  bool open = true;
  for (std::size_t i = 0; i < imu.size() && open; ++i) {
    const Timestamp t = imu[i].t;
    // Close every window that ends at or before this sample (an empty one is a gap).
    while (t >= t0 + static_cast<Timestamp>(j + 1) * w) {
      if (!close_window()) {
        open = false;
        break;
      }
      ++j;
      cur = WindowSums{};
      cur.first = i;
    }
    if (!open) break;
    if (cur.n == 0) cur.first = i;
    ++cur.n;
    cur.gyro += imu[i].gyro;
    cur.accel += imu[i].accel;
  }
  // A window still open at the end of the data is not whole: it is not part of the rest.
  if (seg.ended_by == "motion" && !accepted.empty()) accepted.pop_back();

  seg.windows = accepted.size();
  const double duration = static_cast<double>(seg.windows) * c.window_s;
  auto rel = [&](Timestamp t) { return fmt("%.2f s", to_seconds(t - t0)); };
  if (seg.windows < 2 || duration < c.min_duration_s - 1e-9) {
    std::string what;
    if (seg.ended_by == "motion")
      what = "motion from " + rel(seg.t_motion) + ": that window's mean rate left the rest mean by " +
             fmt("%.3g", seg.gyro_change * kRadToDeg) + " deg/s (gyro_threshold_deg_s = " +
             fmt("%.3g", c.gyro_threshold * kRadToDeg) + ") and its mean specific force by " +
             fmt("%.3g", seg.accel_change) + " m/s^2 (accel_threshold_m_s2 = " + fmt("%.3g", c.accel_threshold) + ")";
    else if (seg.ended_by == "imu_gap")
      what = "a gap in the IMU at " + rel(seg.t_motion) + " (a window_s window with fewer than two samples)";
    else if (seg.ended_by == "max_duration")
      what = "max_duration_s = " + fmt("%.3g", c.max_duration_s);
    else
      what = "the end of the data at " + rel(imu.back().t);
    seg.why = "the rest at the start lasts " + fmt("%.2f", duration) + " s (" + std::to_string(seg.windows) +
              (seg.windows == 1 ? " whole window" : " whole windows") + " of window_s = " + fmt("%.3g", c.window_s) +
              " s" + (seg.ended_by == "motion" ? ", the one before the motion dropped" : "") + "), ended by " + what +
              "; min_duration_s = " + fmt("%.3g", c.min_duration_s) + " and at least two windows are needed";
    return seg;
  }
  seg.found = true;
  seg.begin = accepted.front().first;
  seg.end = accepted.back().first + accepted.back().n;
  seg.t_begin = imu[seg.begin].t;
  seg.t_end = imu[seg.end - 1].t;
  return seg;
}

RestStatistics rest_statistics(const std::vector<ImuSample>& imu, const RestSegment& seg, double window_s) {
  RestStatistics s;
  if (!seg.found || seg.end <= seg.begin + 1) return s;
  const Timestamp w = from_seconds(window_s);
  const std::size_t nw = std::max<std::size_t>(seg.windows, 1);
  auto window_of = [&](const ImuSample& x) {
    return std::min(nw - 1, static_cast<std::size_t>((x.t - seg.t_begin) / w));
  };
  // Pass 1: window means and the grand mean.
  std::vector<WindowSums> win(nw);
  for (std::size_t i = seg.begin; i < seg.end; ++i) {
    WindowSums& b = win[window_of(imu[i])];
    ++b.n;
    b.gyro += imu[i].gyro;
    b.accel += imu[i].accel;
    s.mean_gyro += imu[i].gyro;
    s.mean_accel += imu[i].accel;
  }
  s.samples = seg.end - seg.begin;
  s.windows = nw;
  const double n = static_cast<double>(s.samples);
  s.mean_gyro /= n;
  s.mean_accel /= n;
  s.duration_s = to_seconds(seg.t_end - seg.t_begin);
  s.dt_s = s.duration_s / (n - 1.0);
  // Pass 2: scatter within each window (pooled) and between the window means.
  Vec3 within_g = Vec3::Zero(), within_a = Vec3::Zero();
  for (std::size_t i = seg.begin; i < seg.end; ++i) {
    const WindowSums& b = win[window_of(imu[i])];
    within_g += (imu[i].gyro - b.mean_gyro()).cwiseAbs2();
    within_a += (imu[i].accel - b.mean_accel()).cwiseAbs2();
  }
  std::size_t used = 0;
  Vec3 between_g = Vec3::Zero(), between_a = Vec3::Zero(), mean_of_means_g = Vec3::Zero(), mean_of_means_a = Vec3::Zero();
  for (const WindowSums& b : win) {
    if (b.n == 0) continue;
    ++used;
    mean_of_means_g += b.mean_gyro();
    mean_of_means_a += b.mean_accel();
  }
  mean_of_means_g /= static_cast<double>(used);
  mean_of_means_a /= static_cast<double>(used);
  for (const WindowSums& b : win) {
    if (b.n == 0) continue;
    between_g += (b.mean_gyro() - mean_of_means_g).cwiseAbs2();
    between_a += (b.mean_accel() - mean_of_means_a).cwiseAbs2();
  }
  const double dof_within = std::max(1.0, n - static_cast<double>(used));
  s.sigma_gyro = (within_g / dof_within).cwiseSqrt();
  s.sigma_accel = (within_a / dof_within).cwiseSqrt();
  const Vec3 white_g = s.sigma_gyro / std::sqrt(n), white_a = s.sigma_accel / std::sqrt(n);
  if (used >= 2) {
    const double u = static_cast<double>(used);
    const Vec3 batch_g = (between_g / (u - 1.0) / u).cwiseSqrt(), batch_a = (between_a / (u - 1.0) / u).cwiseSqrt();
    s.sem_gyro = white_g.cwiseMax(batch_g);
    s.sem_accel = white_a.cwiseMax(batch_a);
  } else {
    s.sem_gyro = white_g;
    s.sem_accel = white_a;
  }
  s.gyro_density = s.sigma_gyro * std::sqrt(s.dt_s);
  s.accel_density = s.sigma_accel * std::sqrt(s.dt_s);
  return s;
}

Mat3 level_attitude(const Vec3& f_b, const Mat3& C_bw_pose, const Vec3& up_w) {
  const Vec3 u = C_bw_pose * f_b.normalized();  // body up as the pose source puts it in w
  const Vec3 axis = u.cross(up_w);              // horizontal: the rotation keeps the heading
  const double s = axis.norm();
  if (s < 1e-15) {
    if (u.dot(up_w) > 0) return C_bw_pose;
    // Upside down: half a turn about any horizontal axis.
    const Vec3 h = up_w.cross(std::abs(up_w.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).normalized();
    return so3_exp(kPi * h) * C_bw_pose;
  }
  return so3_exp(axis / s * std::atan2(s, u.dot(up_w))) * C_bw_pose;
}

double isotropic_density(const Vec3& per_axis) { return std::sqrt(per_axis.squaredNorm() / 3.0); }

RestInitResult rest_initialise(const RestStatistics& st, const RestInitInputs& in) {
  RestInitResult r;
  const Vec3 f = st.mean_accel;
  r.specific_force_norm = f.norm();
  // Levelling without a rest bias uses the force less the prior bias; with one, the force itself (b_prior = 0).
  const Vec3 b_prior = in.estimate_bias ? Vec3::Zero() : in.bias_accel;
  const Vec3 up = in.up_w.normalized();
  r.C_bw = in.level ? level_attitude(f - b_prior, in.C_bw_pose, up) : in.C_bw_pose;
  const Mat3& C = r.C_bw;
  if (in.estimate_bias) {
    r.bias_gyro = st.mean_gyro - C.transpose() * in.earth_rate_w;
    r.bias_accel = f - C.transpose() * (in.gravity * up);
    r.P_gyro_bias = st.sem_gyro.cwiseAbs2().asDiagonal();
  } else {
    r.bias_gyro = in.bias_gyro;
    r.bias_accel = in.bias_accel;
  }

  // J maps z = [phi_ref, nabla0, n_f] to [phi, nabla] (derivation at the top of this file).
  Eigen::Matrix<double, 6, 9> J = Eigen::Matrix<double, 6, 9>::Zero();
  const double g = in.gravity;
  const Mat3 M = -skew(up) / g;  // world force error u -> tilt phi_h, with G phi_h = P_h u
  const Mat3 P_v = up * up.transpose();
  const Mat3 P_h = Mat3::Identity() - P_v;
  if (in.level) {
    J.block<3, 3>(0, 0) = P_v;  // heading: the pose's
    J.block<3, 3>(0, 3) = M * C;
    J.block<3, 3>(0, 6) = M * C;
    if (in.estimate_bias) {
      J.block<3, 3>(3, 3) = C.transpose() * P_h * C;
      J.block<3, 3>(3, 6) = -C.transpose() * P_v * C;
    } else {
      J.block<3, 3>(3, 3) = Mat3::Identity();
    }
  } else {
    J.block<3, 3>(0, 0) = Mat3::Identity();
    if (in.estimate_bias) {
      J.block<3, 3>(3, 0) = C.transpose() * skew(g * up);
      J.block<3, 3>(3, 6) = -Mat3::Identity();
    } else {
      J.block<3, 3>(3, 3) = Mat3::Identity();
    }
  }
  Eigen::Matrix<double, 9, 9> Sigma = Eigen::Matrix<double, 9, 9>::Zero();
  Sigma.block<3, 3>(0, 0) = in.P_att;
  Sigma.block<3, 3>(3, 3) = in.P_accel_bias;
  Sigma.block<3, 3>(6, 6) = st.sem_accel.cwiseAbs2().asDiagonal();
  r.P_att_accel = J * Sigma * J.transpose();
  r.P_att_accel = 0.5 * (r.P_att_accel + r.P_att_accel.transpose()).eval();
  return r;
}

}  // namespace slvnav::engine
