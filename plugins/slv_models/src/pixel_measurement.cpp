// The cross-light frame as a pixel-space measurement; see pixel_measurement.hpp.
#include <slvnav_slv_models/pixel_measurement.hpp>

#include <slvnav/nav_math.hpp>

#include <cmath>
#include <limits>

namespace slvnav::slv_models {
namespace {

// Central-difference steps: ~5e-4 px at 10 m for both, far above rounding and far below the curvature scale.
constexpr double kAngleStep = 1e-6;     // rad
constexpr double kPositionStep = 1e-5;  // m

cross_light::FloorSegment segment_of(const FloorLine& line) {
  cross_light::FloorSegment s;
  s.origin = line.node;
  s.dir = Vec2(std::cos(line.psi), std::sin(line.psi));
  s.s_min = -std::numeric_limits<double>::infinity();
  s.s_max = std::numeric_limits<double>::infinity();
  return s;
}

/// Central difference of predict() along one perturbation, into column `col` of J.
template <typename Perturb, typename Matrix>
bool difference(const PixelMeasurement& pm, const NavState& x, const FloorLine& line, double step, Perturb&& perturb,
                Matrix& J, int col) {
  NavState xp = x, xm = x;
  FloorLine lp = line, lm = line;
  perturb(xp, lp, step);
  perturb(xm, lm, -step);
  FrameVector plus, minus;
  if (!pm.predict(xp, lp, plus) || !pm.predict(xm, lm, minus)) return false;
  J.col(col) = (plus - minus) / (2.0 * step);
  return true;
}

}  // namespace

void PixelMeasurement::configure(const cross_light::SensorConfig& sensor, double pixel_noise) {
  sensor_ = sensor;
  forward_ = cross_light::ForwardModel(sensor_, cross_light::FloorPattern::grid(1.0));
  pixel_variance_ = pixel_noise * pixel_noise / 3.0;
}

FrameVector PixelMeasurement::observed(const CrossLightObservation& obs) {
  FrameVector px;
  px << obs.p0_px, obs.p1_px, obs.p2_px, obs.origin_px;
  return px;
}

bool PixelMeasurement::predict(const NavState& x, const FloorLine& line, FrameVector& px) const {
  cross_light::FrameFeatures f;
  const Vec3 node_w(line.node.x(), line.node.y(), 0.0);
  if (!forward_.features_on_line(cross_light::camera_pose_from_body(sensor_, x.C_bw, x.p_w), segment_of(line), node_w,
                                 f)) {
    return false;
  }
  px << f.p0, f.p1, f.p2, f.o;
  return px.allFinite();
}

bool PixelMeasurement::jacobian_state(const NavState& x, const FloorLine& line,
                                      Eigen::Matrix<double, kFramePixels, 6>& H) const {
  for (int i = 0; i < 3; ++i) {
    auto rotate = [i](NavState& s, FloorLine&, double h) { s.C_bw = so3_exp(h * Vec3::Unit(i)) * s.C_bw; };
    auto shift = [i](NavState& s, FloorLine&, double h) { s.p_w(i) += h; };
    if (!difference(*this, x, line, kAngleStep, rotate, H, i) ||
        !difference(*this, x, line, kPositionStep, shift, H, 3 + i)) {
      return false;
    }
  }
  return H.allFinite();
}

bool PixelMeasurement::jacobian_line(const NavState& x, const FloorLine& line,
                                     Eigen::Matrix<double, kFramePixels, kLineDim>& J) const {
  for (int i = 0; i < 2; ++i) {
    auto shift = [i](NavState&, FloorLine& l, double h) { l.node(i) += h; };
    if (!difference(*this, x, line, kPositionStep, shift, J, i)) return false;
  }
  auto turn = [](NavState&, FloorLine& l, double h) { l.psi += h; };
  return difference(*this, x, line, kAngleStep, turn, J, 2) && J.allFinite();
}

bool PixelMeasurement::line_from_pixels(const NavState& x, const FrameVector& px, FloorLine& out) const {
  const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor_, x.C_bw, x.p_w);
  Vec2 floor[3];
  const int pixel_index[3] = {1, 2, 3};  // p1, p2, node
  for (int k = 0; k < 3; ++k) {
    Vec3 X_w;
    if (!cross_light::pixel_floor_point(sensor_.camera, pose.C_cw, pose.p_w, px.segment<2>(2 * pixel_index[k]), X_w)) {
      return false;
    }
    floor[k] = X_w.head<2>();
  }
  const Vec2 d = floor[0] - floor[1];
  if (!(d.norm() > 0.0)) return false;
  out.node = floor[2];
  out.psi = std::atan2(d.y(), d.x());
  return std::isfinite(out.psi) && out.node.allFinite();
}

}  // namespace slvnav::slv_models
