// PixelMeasurement: the predicted pixels against the simulator's renderer, the state Jacobian against differences
// of independently rendered frames, the structure of the line Jacobian, the line recovered from a frame's pixels,
// and the left null space.
#include <slvnav_slv_models/pixel_measurement.hpp>

#include "model_support.hpp"

#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using test::FrameRenderer;
using test::with_error;

struct Fixture {
  FrameRenderer r;
  PixelMeasurement pm;
  NavState truth;
  cross_light::FrameFeatures f;
  CrossLightObservation obs;
  FloorLine line;
  explicit Fixture(double height) {
    pm.configure(r.sensor, 0.5);
    truth.C_bw = dcm_from_euler(2.0 * kDegToRad, -3.0 * kDegToRad, 25.0 * kDegToRad);
    truth.p_w = Vec3(0.3, 0.2, height);
    std::mt19937 rng(1);
    EXPECT_TRUE(r.observe(truth.C_bw, truth.p_w, 0, 0.0, rng, obs, &f));
    line = FloorLine{f.node_w.head<2>(), std::atan2(f.dir_w.y(), f.dir_w.x())};
  }
  /// The renderer's noise-free pixels of the body state x, keeping the fixture's segment and node (keep_segment:
  /// the image track prefers them; the forward model's truth confirms it is the fixture's line and node).
  FrameVector rendered(const NavState& x) {
    std::mt19937 rng(1);
    CrossLightObservation o;
    cross_light::FrameFeatures g;
    EXPECT_TRUE(r.observe(x.C_bw, x.p_w, 0, 0.0, rng, o, &g, true));
    EXPECT_EQ(g.segment, f.segment);
    EXPECT_EQ(o.track, obs.track);
    return PixelMeasurement::observed(o);
  }
};

TEST(PixelMeasurement, PredictsTheRenderersPixels) {
  for (double h : {2.5, 10.0}) {
    Fixture fx(h);
    FrameVector px;
    ASSERT_TRUE(fx.pm.predict(fx.truth, fx.line, px));
    EXPECT_LT((px - PixelMeasurement::observed(fx.obs)).cwiseAbs().maxCoeff(), 1e-9) << h;
    EXPECT_DOUBLE_EQ(fx.pm.pixel_variance(), 0.25 / 3.0);
  }
}

TEST(PixelMeasurement, StateJacobianMatchesRenderedDifferences) {
  for (double h : {2.5, 10.0}) {
    Fixture fx(h);
    Eigen::Matrix<double, kFramePixels, 6> H;
    ASSERT_TRUE(fx.pm.jacobian_state(fx.truth, fx.line, H));
    for (int j = 0; j < 6; ++j) {
      // Larger steps than the model's own (1e-6 rad, 1e-5 m), through the renderer's segment selection.
      const double step = j < 3 ? 1e-4 : 1e-3;
      Vec3 dphi = Vec3::Zero(), dp = Vec3::Zero();
      (j < 3 ? dphi : dp)(j % 3) = step;
      const FrameVector col =
          (fx.rendered(with_error(fx.truth, dphi, dp)) - fx.rendered(with_error(fx.truth, -dphi, -dp))) / (2 * step);
      EXPECT_LT((col - H.col(j)).norm(), 1e-4 * H.col(j).norm() + 1e-6) << "h " << h << " column " << j;
    }
  }
}

TEST(PixelMeasurement, LineJacobianHasTheGeometrysStructure) {
  Fixture fx(2.5);
  Eigen::Matrix<double, kFramePixels, kLineDim> J;
  ASSERT_TRUE(fx.pm.jacobian_line(fx.truth, fx.line, J));
  // Sliding the node along its own line moves the node pixel only; turning the line about the node moves all but
  // the node pixel and the cross centre p0 (the laser cross does not see the pattern).
  const Vec2 dir(std::cos(fx.line.psi), std::sin(fx.line.psi));
  const FrameVector slide = J.leftCols<2>() * dir;
  EXPECT_LT(slide.head<6>().norm(), 1e-6);
  EXPECT_GT(slide.tail<2>().norm(), 10.0);
  EXPECT_LT(J.col(2).head<2>().norm(), 1e-6);
  EXPECT_LT(J.col(2).tail<2>().norm(), 1e-6);
  EXPECT_GT(J.col(2).segment<4>(2).norm(), 10.0);
  EXPECT_LT(J.leftCols<2>().topRows<2>().norm(), 1e-6);  // nor does p0 see the node
}

TEST(PixelMeasurement, LineFromPixelsRecoversTheSegment) {
  for (double h : {2.5, 10.0}) {
    Fixture fx(h);
    FloorLine l;
    ASSERT_TRUE(fx.pm.line_from_pixels(fx.truth, PixelMeasurement::observed(fx.obs), l));
    EXPECT_LT((l.node - fx.line.node).norm(), 1e-9) << h;
    EXPECT_NEAR(std::sin(l.psi - fx.line.psi), 0.0, 1e-9) << h;  // the direction up to its sign
  }
}

TEST(PixelMeasurement, LeftNullSpaceIsOrthonormalAndAnnihilates) {
  Eigen::Matrix<double, 16, 3> A = Eigen::Matrix<double, 16, 3>::Random();
  const Eigen::Matrix<double, 16, 13> N = left_null_space<16, 3>(A);
  EXPECT_LT((N.transpose() * A).norm(), 1e-12);
  EXPECT_LT((N.transpose() * N - Eigen::Matrix<double, 13, 13>::Identity()).norm(), 1e-12);
}

}  // namespace
}  // namespace slvnav::slv_models
