#include <slvnav_ins/mechanization.hpp>

namespace slvnav::ins {

void strapdown_step(const MechanizationConfig& config, const ImuSample& a, const ImuSample& b, NavState& x,
                    StepLinearization& lin, EarthRotationCache* earth) {
  const double T = to_seconds(b.t - a.t);
  const Vec3& omega_ie = config.omega_ie_w;

  const Vec3 w_a = a.gyro - x.bias_gyro;
  const Vec3 w_b = b.gyro - x.bias_gyro;
  const Vec3 f_a = a.accel - x.bias_accel;
  const Vec3 f_b = b.accel - x.bias_accel;
  const Vec3 w_mid = 0.5 * (w_a + w_b);
  const Vec3 f_mid = 0.5 * (f_a + f_b);

  // Body rotation vectors over [0, T] and [0, T/2] for a linearly varying rate (coning term included).
  const Vec3 theta = 0.5 * T * (w_a + w_b) + (T * T / 12.0) * w_a.cross(w_b);
  const double h = 0.5 * T;
  const Vec3 theta_half = 0.5 * h * (w_a + w_mid) + (h * h / 12.0) * w_a.cross(w_mid);

  // dC/dt = C [w x] - [omega_ie x] C has the exact solution Exp(-omega_ie t) C0 Exp(theta(t)).
  EarthRotationCache local;  // no cache: computed for this step
  EarthRotationCache& e = earth != nullptr ? *earth : local;
  if (e.T != T) {
    e.T = T;
    e.half = so3_exp(-h * omega_ie);
    e.full = so3_exp(-T * omega_ie);
  }
  const Mat3 C0 = x.C_bw;
  const Mat3 C_half = e.half * C0 * so3_exp(theta_half);
  const Mat3 C1 = e.full * C0 * so3_exp(theta);

  const Vec3 fw0 = C0 * f_a;
  const Vec3 fw_half = C_half * f_mid;
  const Vec3 fw1 = C1 * f_b;

  const Vec3 v0 = x.v_w;
  const Vec3 g_w = config.gravity_w(x.p_w.z() + h * v0.z());
  const Vec3 dv_specific = (T / 6.0) * (fw0 + 4.0 * fw_half + fw1);  // Simpson
  // Coriolis by Simpson as well, with v at the midpoint from the quadratic through fw0, fw_half, fw1 (its integral
  // over the first half step is T/24 (5 fw0 + 8 fw_half - fw1)) and a predicted v at the end.
  const Vec3 v_half = v0 + (T / 24.0) * (5.0 * fw0 + 8.0 * fw_half - fw1) + h * (g_w - 2.0 * omega_ie.cross(v0));
  const Vec3 v_pred = v0 + dv_specific + T * (g_w - 2.0 * omega_ie.cross(v_half));
  const Vec3 v1 = v0 + dv_specific + T * g_w - (T / 3.0) * omega_ie.cross(v0 + 4.0 * v_half + v_pred);

  const Vec3 acc0 = fw0 + g_w - 2.0 * omega_ie.cross(v0);
  const Vec3 acc1 = fw1 + g_w - 2.0 * omega_ie.cross(v1);
  x.p_w += 0.5 * T * (v0 + v1) - (T * T / 12.0) * (acc1 - acc0);
  x.v_w = v1;
  x.C_bw = C1;
  x.t = b.t;

  lin.dt = T;
  lin.C_bw_start = C0;
  lin.f_w_start = fw0;
  lin.C_bw_mid = C_half;
  lin.f_w_mid = fw_half;
  lin.C_bw_end = C1;
  lin.f_w_end = fw1;
}

}  // namespace slvnav::ins
