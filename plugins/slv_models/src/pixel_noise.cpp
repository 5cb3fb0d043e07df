// First-order pixel-noise propagation through the cross-light solver; see pixel_noise.hpp.
#include <slvnav_slv_models/pixel_noise.hpp>

#include <cmath>
#include <limits>

namespace slvnav::slv_models {

Status PixelNoise::configure(const cross_light::SensorConfig& sensor, double pixel_noise) {
  if (!(pixel_noise >= 0.0) || !std::isfinite(pixel_noise)) return Status::error("pixel_noise_px must be >= 0");
  sensor_ = sensor;
  // The Jacobian is taken at pixels re-rendered from the solved pose; they differ from the real ones by the noise,
  // so the solver's gates could fail where the real frame passed. The gates are about usability, not the model.
  sensor_.gates.min_b_px = 0.0;
  sensor_.gates.min_h_px = 0.0;
  sensor_.gates.margin_px = -std::numeric_limits<double>::max();
  sensor_.gates.min_line_angle = 0.0;
  sensor_.gates.max_tilt = 0.5 * kPi - 1e-6;
  forward_ = cross_light::ForwardModel(sensor_, cross_light::FloorPattern::grid(1.0));
  pixel_variance_ = pixel_noise * pixel_noise / 3.0;
  return Status::ok();
}

bool PixelNoise::pixels_of(const Mat3& R_oc, const Vec3& T_oc, FramePixels& out) const {
  // A local floor frame l with the forward model's conventions (floor z_l = 0, z_l up): x_l = X_o, y_l = -Y_o,
  // z_l = -Z_o, origin at the node. C_ol = diag(1, -1, -1); the camera is C_cl = C_ol R_oc^T, at -C_cl T_oc.
  const Mat3 C_ol = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  cross_light::CameraPose pose;
  pose.C_cw = C_ol * R_oc.transpose();
  pose.p_w = -pose.C_cw * T_oc;
  cross_light::FloorSegment line;
  line.origin = Vec2::Zero();
  line.dir = Vec2::UnitX();
  line.s_min = -std::numeric_limits<double>::infinity();
  line.s_max = std::numeric_limits<double>::infinity();
  cross_light::FrameFeatures f;
  if (!forward_.features_on_line(pose, line, Vec3::Zero(), f)) return false;
  out.px[0] = f.p0;
  out.px[1] = f.p1;
  out.px[2] = f.p2;
  out.px[3] = f.o;
  out.x_sign = f.x_sign;
  return true;
}

bool PixelNoise::solve(const FramePixels& pixels, const Eigen::Matrix<double, kPixelDim, 1>& delta,
                       cross_light::SegmentPose& out) const {
  Vec2 p[4];
  for (int i = 0; i < 4; ++i) p[i] = pixels.px[i] + delta.segment<2>(2 * i);
  return cross_light::solve_frame(sensor_, p[0], p[1], p[2], p[3], pixels.x_sign, out) ==
         cross_light::SolveReason::kOk;
}

}  // namespace slvnav::slv_models
