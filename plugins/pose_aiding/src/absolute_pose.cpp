// absolute_pose: see absolute_pose.hpp.
#include <slvnav_pose_aiding/absolute_pose.hpp>

#include <cmath>
#include <string>

namespace slvnav::pose_aiding {

Mat3 so3_left_jacobian_inverse(const Vec3& theta) {
  // Barfoot, "State Estimation for Robotics" (7.77): I - 1/2 K + (1/t^2 - (1 + cos t) / (2 t sin t)) K^2, with
  // (1 + cos t) / sin t = cot(t/2), which stays finite up to t = pi (where it is 0).
  const double t = theta.norm();
  const Mat3 K = skew(theta);
  const double c = t < 1e-4 ? 1.0 / 12.0 + t * t / 720.0 : 1.0 / (t * t) - 1.0 / (2.0 * t * std::tan(0.5 * t));
  return Mat3::Identity() - 0.5 * K + c * K * K;
}

Status AbsolutePoseModel::configure(const Params& params) {
  const int rows = params.choice<int>("rows");
  use_attitude_ = rows != choice_index(kRowsChoices, "position");
  use_position_ = rows != choice_index(kRowsChoices, "attitude");
  const std::vector<double>& att = params.reals("attitude_sigma");
  const std::vector<double>& pos = params.reals("position_sigma");
  attitude_sigma_ = Vec3(att[0], att[1], att[2]);
  position_sigma_ = Vec3(pos[0], pos[1], pos[2]);
  if (use_attitude_ && !(attitude_sigma_.minCoeff() > 0.0)) {
    return Status::error("attitude_sigma_deg: every entry must be > 0 (R must be positive definite); use rows: "
                         "position to fuse the position alone");
  }
  if (use_position_ && !(position_sigma_.minCoeff() > 0.0)) {
    return Status::error("position_sigma_mm: every entry must be > 0 (R must be positive definite); use rows: "
                         "attitude to fuse the attitude alone");
  }
  return Status::ok();
}

Outcome AbsolutePoseModel::linearize(const Sample& sample, const NavState& predicted, Linearization& out) {
  const PoseSample* fix = std::get_if<PoseSample>(&sample);
  if (fix == nullptr) return Outcome::kWrongSample;
  out = Linearization{};
  int row = 0;
  if (use_attitude_) {
    const Vec3 z = so3_log(predicted.C_bw * fix->C_bw.transpose());
    out.z.segment<3>(row) = z;
    out.H.block<3, 3>(row, err::kAtt) = so3_left_jacobian_inverse(z);
    out.R.block<3, 3>(row, row) = attitude_sigma_.cwiseAbs2().asDiagonal();
    row += 3;
  }
  if (use_position_) {
    out.z.segment<3>(row) = predicted.p_w - fix->p_w;
    out.H.block<3, 3>(row, err::kPos) = Mat3::Identity();
    out.R.block<3, 3>(row, row) = position_sigma_.cwiseAbs2().asDiagonal();
    row += 3;
  }
  out.dim = row;
  static constexpr const char* kPose[6] = {"rad", "rad", "rad", "m", "m", "m"};
  out.row_units = use_attitude_ ? kPose : kPose + 3;  // attitude rows first, then position
  return Outcome::kOk;
}

}  // namespace slvnav::pose_aiding
