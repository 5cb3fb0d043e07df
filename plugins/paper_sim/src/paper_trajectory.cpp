#include <slvnav_paper_sim/paper_trajectory.hpp>

#include <slvnav/earth_model.hpp>

#include <cmath>
#include <string>
#include <utility>

namespace slvnav::paper_sim {

Vec3 EarthSettings::omega_ie_w() const { return earth_rate ? earth::rotation_rate_enu(latitude) : Vec3::Zero(); }

Vec3 EarthSettings::gravity_w(double height) const {
  if (constant_gravity) return Vec3(0.0, 0.0, -gravity_constant);
  return earth::gravity_enu(latitude, reference_height + height);
}

Vec3 EarthSettings::gravity_w_per_height() const {
  if (constant_gravity) return Vec3::Zero();
  // earth::normal_gravity is linear in height (first-order free-air term), so this central difference is its
  // exact gradient; it stays second-order accurate should the model gain curvature.
  return 0.5 * (earth::gravity_enu(latitude, reference_height + 1.0) -
                earth::gravity_enu(latitude, reference_height - 1.0));
}

FlightTruth::Kinematics FlightTruth::kinematics(double t) const {
  Kinematics k;
  k.fp = curve_.evaluate(t);
  const FlightPoint& fp = k.fp;
  k.g_w = earth_.gravity_w(fp.p_w.z());
  const Vec3 g_dot_w = earth_.gravity_w_per_height() * fp.v_w.z();

  // Thrust axis along a_w - g_w, expressed in the yaw-only frame: u = Rz(yaw)^T (a_w - g_w). With
  // C_bw = Rz(yaw) Ry(pitch) Rx(roll) the body z axis is Rz(yaw) (s_p c_r, -s_r, c_p c_r), hence:
  const Mat3 C_yaw_t = rot_z(fp.yaw).transpose();
  const Vec3 u = C_yaw_t * (fp.a_w - k.g_w);
  // du/dt = Rz^T (j_w - dg_w/dt) - yaw_rate e_z x u
  const Vec3 u_dot = C_yaw_t * (fp.j_w - g_dot_w) - fp.yaw_rate * Vec3(-u.y(), u.x(), 0.0);
  const double r2 = u.x() * u.x() + u.z() * u.z();
  const double r = std::sqrt(r2);
  const double pitch = std::atan2(u.x(), u.z());
  const double roll = std::atan2(-u.y(), r);
  const double pitch_rate = (u.z() * u_dot.x() - u.x() * u_dot.z()) / r2;
  const double r_dot = (u.x() * u_dot.x() + u.z() * u_dot.z()) / r;
  const double roll_rate = (u.y() * r_dot - r * u_dot.y()) / u.squaredNorm();
  k.C_bw = dcm_from_euler(roll, pitch, fp.yaw);

  // ZYX Euler rates -> body rate w.r.t. the world, in body axes.
  const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch), cp = std::cos(pitch);
  k.omega_wb_b = Vec3(roll_rate - fp.yaw_rate * sp, pitch_rate * cr + fp.yaw_rate * sr * cp,
                      -pitch_rate * sr + fp.yaw_rate * cr * cp);
  return k;
}

PoseSample FlightTruth::at(double t) const {
  const Kinematics k = kinematics(t);
  const Vec3 omega_ie_w = earth_.omega_ie_w();
  const Mat3 C_wb = k.C_bw.transpose();
  PoseSample s;
  s.t = from_seconds(t);
  s.C_bw = k.C_bw;
  s.p_w = k.fp.p_w;
  s.v_w = k.fp.v_w;
  s.omega_b = k.omega_wb_b + C_wb * omega_ie_w;
  // Inverse of dv_w/dt = C_bw f_b - 2 omega_ie x v_w + g_w (docs/math.md §4, Earth-fixed ENU).
  s.f_b = C_wb * (k.fp.a_w + 2.0 * omega_ie_w.cross(k.fp.v_w) - k.g_w);
  s.flags = PoseSample::kHasVelocity | PoseSample::kHasRates;
  return s;
}

Vec3 FlightTruth::omega_wb_b(double t) const { return kinematics(t).omega_wb_b; }

Status FlightTruth::check_flyable(const char* key) const {
  constexpr int kChecksPerSecond = 100;
  const double t0 = curve_.t_first(), t1 = curve_.t_last();
  const int n = static_cast<int>(std::ceil((t1 - t0) * kChecksPerSecond));
  for (int i = 0; i <= n; ++i) {
    const double t = std::min(t1, t0 + i / static_cast<double>(kChecksPerSecond));
    double z, a_z;
    curve_.vertical(t, z, a_z);  // evaluate(t)'s height and vertical acceleration
    const double thrust_up = a_z - earth_.gravity_w(z).z();
    if (!(thrust_up > 0.0)) {
      return Status::error(std::string(key) + ": at t = " + std::to_string(t) +
                           " s the path accelerates downward faster than gravity (a_z = " +
                           std::to_string(a_z) + " m/s^2); a multirotor cannot fly it: give that segment more time");
    }
  }
  return Status::ok();
}

Status PaperTrajectory::configure(const Params& params) {
  rate_hz_ = params.real("rate");
  EarthSettings earth;
  earth.latitude = params.real("latitude");
  earth.reference_height = params.real("reference_height");
  earth.earth_rate = params.boolean("earth_rate");
  earth.constant_gravity = params.choice<int>("gravity") == choice_index(kGravityChoices, "constant");
  earth.gravity_constant = params.real("gravity_constant");
  WaypointCurve curve;
  if (Status s = WaypointCurve::from_flat(params.reals("waypoints"), "waypoints", curve); !s) return s;
  truth_ = FlightTruth(std::move(curve), earth);
  return truth_.check_flyable("waypoints");
}

Status PaperTrajectory::start(const RunContext& context) {
  t_end_ = context.t_end;
  reporter_ = context.reporter;
  return Status::ok();
}

Status PaperTrajectory::generate(Emitter& out) {
  const double t_last = truth_.curve().t_last();
  double t_stop = t_last;
  if (t_end_ > 0) {
    t_stop = std::min(t_last, to_seconds(t_end_));
    if (to_seconds(t_end_) > t_last && reporter_ != nullptr) {
      reporter_->warn("the flight ends at " + std::to_string(t_last) + " s, before the run's end " +
                      std::to_string(to_seconds(t_end_)) + " s; no truth after it");
    }
  }
  // Sample k at exactly k / rate on the nanosecond clock; evaluate at the timestamp itself so that truth and its
  // time stamp agree to the bit.
  for (std::int64_t k = 0;; ++k) {
    const Timestamp t = static_cast<Timestamp>(std::llround(static_cast<double>(k) * 1e9 / rate_hz_));
    const double t_s = to_seconds(t);
    if (t_s > t_stop + 1e-9) break;
    PoseSample sample = truth_.at(t_s);
    sample.t = t;
    out.emit(0, std::move(sample));
  }
  return Status::ok();
}

}  // namespace slvnav::paper_sim
