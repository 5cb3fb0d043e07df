// floor_features_pose: the features of a frame from the forward model (checked against a brute-force enumeration),
// the pixel-space fit against the known INS error (noise-free: exact; noisy: its covariance against the Monte
// Carlo scatter), the cell association from the prior (decided, undecided, a shift of most of a cell), the
// acquiring -> tracking -> lost states, and wrong labels refused by the fit's residual test.
#include <slvnav_slv_models/floor_features_pose.hpp>

#include "model_support.hpp"

#include <slvnav/chi_square.hpp>
#include <slvnav/random.hpp>

#include <gtest/gtest.h>

#include <algorithm>

namespace slvnav::slv_models {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingReporter;
using test::with_error;

// The 1-2 m layout of the real-flight configuration: 90 deg HFOV, +-60 deg cross, 0.5 m grid.
constexpr double kSpacing = 0.5;

cross_light::SensorSettings wide_settings() {
  cross_light::SensorSettings s = cross_light::sensor_a_settings();
  s.hfov = 90.0 * kDegToRad;
  s.plane_1 = cross_light::Vec4(0.8660254037844386, -0.5, 0.0, -0.17320508075688773);
  s.plane_2 = cross_light::Vec4(0.8660254037844386, 0.5, 0.0, -0.17320508075688773);
  return s;
}

/// The wide layout of wide_settings() with the grid of kSpacing, as YAML keys, plus `more` lines.
std::string model_yaml(const std::string& more = "") {
  return "hfov_deg: 90\n"
         "plane_1: [0.8660254037844386, -0.5, 0.0, -0.17320508075688773]\n"
         "plane_2: [0.8660254037844386, 0.5, 0.0, -0.17320508075688773]\n"
         "grid_spacing_m: " + std::to_string(kSpacing) + "\n" + more;
}

Params model_params(const std::string& more = "") { return params_from_yaml(kFloorFeaturesPoseParams.items, model_yaml(more)); }

struct Scene {
  cross_light::SensorConfig sensor;
  cross_light::ForwardModel model{cross_light::SensorConfig{}, cross_light::FloorPattern::grid(kSpacing)};
  Scene() {
    EXPECT_TRUE(cross_light::build_sensor(wide_settings(), sensor).is_ok());
    model = cross_light::ForwardModel(sensor, cross_light::FloorPattern::grid(kSpacing));
  }
  FloorFeatures features(const NavState& truth, double noise = 0.0, Xoshiro256* rng = nullptr) const {
    FloorFeatures f;
    EXPECT_TRUE(model.floor_features(cross_light::camera_pose_from_body(sensor, truth.C_bw, truth.p_w),
                                     60.0 * kDegToRad, 0.05, f));
    f.t = truth.t;
    if (noise > 0.0) {
      const auto jitter = [&](Vec2& p) { p += Vec2(rng->uniform_symmetric(noise), rng->uniform_symmetric(noise)); };
      for (Vec2& n : f.nodes_px) jitter(n);
      for (auto& c : f.crossings) jitter(c.px);
      if (f.has_centre) jitter(f.centre_px);
    }
    return f;
  }
};

NavState truth_at(double yaw_deg, const Vec3& p) {
  NavState x;
  x.C_bw = dcm_from_euler(3.0 * kDegToRad, -4.0 * kDegToRad, yaw_deg * kDegToRad);
  x.p_w = p;
  return x;
}

ErrorMatrix prior(double position_sigma, double attitude_sigma_deg = 0.2) {
  ErrorMatrix P = ErrorMatrix::Identity() * 1e-6;
  P.block<3, 3>(err::kAtt, err::kAtt) = Mat3::Identity() * std::pow(attitude_sigma_deg * kDegToRad, 2);
  P.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity() * position_sigma * position_sigma;
  return P;
}

FloorFeaturesPoseModel configured(int acquire_frames) {
  const Params p = model_params("acquire_frames: " + std::to_string(acquire_frames));
  FloorFeaturesPoseModel m;
  EXPECT_TRUE(m.configure(p).is_ok());
  EXPECT_TRUE(m.start(RunContext{}).is_ok());
  return m;
}

TEST(FloorFeatures, TheForwardModelListsEveryNodeInViewAndCrossingsOnGridLines) {
  const Scene scene;
  const NavState x = truth_at(27.0, Vec3(0.13, -0.31, 1.4));
  const cross_light::CameraPose cam = cross_light::camera_pose_from_body(scene.sensor, x.C_bw, x.p_w);
  FloorFeatures f;
  ASSERT_TRUE(scene.model.floor_features(cam, 60.0 * kDegToRad, 0.05, f));
  // Brute force: every node of a wide square, projected directly.
  std::vector<Vec2> expect;
  for (int i = -40; i <= 40; ++i) {
    for (int j = -40; j <= 40; ++j) {
      const Vec3 N(i * kSpacing, j * kSpacing, 0.0);
      const Vec3 ray = N - cam.p_w;
      const Vec3 Xc = cam.C_cw.transpose() * ray;
      if (Xc.z() <= 0.0 || -ray.z() < std::cos(60.0 * kDegToRad) * ray.norm()) continue;
      const Vec2 px = cross_light::project(scene.sensor.camera, Xc);
      if (cross_light::inside_image(scene.sensor.camera, px, scene.sensor.gates.margin_px)) expect.push_back(px);
    }
  }
  ASSERT_GT(expect.size(), 8u);
  ASSERT_EQ(f.nodes_px.size(), expect.size());
  for (const Vec2& e : expect) {
    const bool found = std::any_of(f.nodes_px.begin(), f.nodes_px.end(), [&](const Vec2& n) { return (n - e).norm() < 1e-9; });
    EXPECT_TRUE(found) << e.transpose();
  }
  // Each crossing's ray meets its laser plane on the floor, on a grid line, away from the nodes.
  ASSERT_GT(f.crossings.size(), 3u);
  for (const auto& c : f.crossings) {
    const Vec3 r = cross_light::pixel_ray(scene.sensor.camera, c.px);
    const auto& pl = scene.sensor.plane[c.laser];
    const Vec3 Xw = cam.p_w + cam.C_cw * ((-pl.d / pl.n.dot(r)) * r);
    EXPECT_NEAR(Xw.z(), 0.0, 1e-9);
    const double dx = std::abs(Xw.x() - kSpacing * std::round(Xw.x() / kSpacing));
    const double dy = std::abs(Xw.y() - kSpacing * std::round(Xw.y() / kSpacing));
    EXPECT_LT(std::min(dx, dy), 1e-9);
    EXPECT_GE(std::max(dx, dy), 0.05);
  }
  // The centre is the paper's P0 when the one-segment frame exists.
  cross_light::FrameFeatures one;
  if (scene.model.render(cam, nullptr, one) == cross_light::FrameReason::kOk) {
    ASSERT_TRUE(f.has_centre);
    EXPECT_LT((f.centre_px - one.p0).norm(), 1e-9);
  }
}

TEST(FloorFeaturesPose, NoiseFreeFramesGiveTheINSErrorExactlyAfterTheCommit) {
  const Scene scene;
  FloorFeaturesPoseModel model = configured(3);
  const NavState truth = truth_at(-40.0, Vec3(2.2, 1.1, 1.6));
  const Vec3 phi(0.15 * kDegToRad, -0.1 * kDegToRad, 0.3 * kDegToRad), dP(0.12, -0.07, 0.03);
  const NavState ins = with_error(truth, phi, dP);
  for (int k = 0; k < 3; ++k) {
    model.prior_covariance(prior(0.05));
    Linearization lin;
    ASSERT_EQ(model.linearize(Sample{scene.features(truth)}, ins, lin), Outcome::kOk);
    // Two frames acquiring (tilt, heading, height: 4 rows), then the commit (6 rows).
    ASSERT_EQ(lin.dim, k < 2 ? 4 : 6) << k;
    const double expect[6] = {phi.x(), phi.y(), phi.z(), dP.x(), dP.y(), dP.z()};
    const int idx4[4] = {0, 1, 2, 5};
    for (int r = 0; r < lin.dim; ++r) {
      const int i = lin.dim == 6 ? r : idx4[r];
      EXPECT_NEAR(lin.z[r], expect[i], i < 3 ? 1e-8 : 1e-7) << k << " row " << r;
    }
    UpdateResult accepted;
    accepted.accepted = true;
    model.on_corrected(Sample{scene.features(truth)}, ins, accepted);
  }
  EXPECT_EQ(model.state(), FloorFeaturesPoseModel::State::kTracking);
  EXPECT_GT(model.last_fit().nodes, 10);
  EXPECT_GT(model.last_fit().crossings, 3);
  // The cell offset is the INS horizontal error as the floor points see it: dP plus what the attitude error moves
  // them by (up to height x |phi| across the view).
  EXPECT_NEAR(model.last_fit().offset.x(), dP.x(), 2.0 * truth.p_w.z() * phi.norm());
}

TEST(FloorFeaturesPose, TheFitCovarianceMatchesTheScatterUnderPixelNoise) {
  // 400 frames with uniform noise a = 0.5 px: the 6-dof NEES of the compressed measurement against the known
  // error has mean 6 (99.9 % band of the mean of 400 chi-square(6): 6 +- 0.6) and the residual chi-square its dof.
  const Scene scene;
  FloorFeaturesPoseModel model = configured(1);
  Xoshiro256 rng(42);
  const NavState truth = truth_at(12.0, Vec3(-0.4, 0.9, 1.2));
  const Vec3 phi(0.05 * kDegToRad, 0.08 * kDegToRad, -0.1 * kDegToRad), dP(0.01, 0.02, -0.005);
  const NavState ins = with_error(truth, phi, dP);
  Eigen::Matrix<double, 6, 1> e_true;
  e_true << phi, dP;
  double nees = 0.0, resid_ratio = 0.0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    model.prior_covariance(prior(0.03));
    Linearization lin;
    ASSERT_EQ(model.linearize(Sample{scene.features(truth, 0.5, &rng)}, ins, lin), Outcome::kOk);
    ASSERT_EQ(lin.dim, 6);
    const Eigen::Matrix<double, 6, 1> d = lin.z.head<6>() - e_true;
    nees += d.dot(lin.R.topLeftCorner<6, 6>().inverse() * d);
    resid_ratio += model.last_fit().residual_chi2 / model.last_fit().residual_dof;
  }
  nees /= n;
  resid_ratio /= n;
  std::printf("fit NEES %.3f (6 dof), residual chi2 / dof %.3f; attitude sigma %.4f deg, position sigma %.2f mm\n",
              nees, resid_ratio, std::sqrt(model.last_fit().covariance(0, 0)) * kRadToDeg,
              1e3 * std::sqrt(model.last_fit().covariance(3, 3)));
  EXPECT_NEAR(nees, 6.0, 0.6);
  EXPECT_NEAR(resid_ratio, 1.0, 0.05);
}

TEST(FloorFeaturesPose, TheCellComesFromThePriorAndAWidePriorDecidesNothing) {
  const Scene scene;
  const NavState truth = truth_at(70.0, Vec3(0.6, -1.3, 1.8));
  // 0.32 m east: most of a 0.5 m cell; the frame says -0.18 m or 0.32 m (or further cells), the prior decides.
  const NavState ins = with_error(truth, Vec3::Zero(), Vec3(0.32, 0.0, 0.0));
  {
    FloorFeaturesPoseModel model = configured(1);
    model.prior_covariance(prior(0.1));  // 0.1 m: the wrap hypotheses 0.32 and -0.18 are both plausible
    Linearization lin;
    ASSERT_EQ(model.linearize(Sample{scene.features(truth)}, ins, lin), Outcome::kOk);
    EXPECT_EQ(lin.dim, 4);  // undecided: attitude and height only
    EXPECT_EQ(model.state(), FloorFeaturesPoseModel::State::kAcquiring);
  }
  {
    FloorFeaturesPoseModel model = configured(1);
    model.prior_covariance(prior(0.05));
    Linearization lin;
    // The association is only as good as the prior: a 0.32 m error is 6 sigma of a 5 cm prior, so the model picks
    // the cell the prior favours (-0.18 m, 3.6 sigma) and the rows say so (a filter would take a 0.5 m jump).
    ASSERT_EQ(model.linearize(Sample{scene.features(truth)}, ins, lin), Outcome::kOk);
    ASSERT_EQ(lin.dim, 6);
    EXPECT_NEAR(lin.z[3], 0.32 - kSpacing, 1e-6);  // the wrong cell, as the prior says
  }
  {
    FloorFeaturesPoseModel model = configured(1);
    model.prior_covariance(prior(0.25));  // sigma 0.25 m against a 0.32 m error: the model commits only if sure
    Linearization lin;
    ASSERT_EQ(model.linearize(Sample{scene.features(truth)}, ins, lin), Outcome::kOk);
    EXPECT_EQ(lin.dim, 4);
  }
}

TEST(FloorFeaturesPose, TrackingIsLostWhenThePriorGrowsAndReacquiredAfter) {
  const Scene scene;
  FloorFeaturesPoseModel model = configured(2);
  RecordingReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(model.start(ctx).is_ok());
  const NavState truth = truth_at(5.0, Vec3(1.0, 1.0, 1.5));
  const NavState ins = with_error(truth, Vec3::Zero(), Vec3(0.02, 0.01, 0.0));
  const auto frame = [&](double sigma) {
    model.prior_covariance(prior(sigma));
    Linearization lin;
    const bool ok = model.linearize(Sample{scene.features(truth)}, ins, lin) == Outcome::kOk;
    UpdateResult r;
    r.accepted = ok;
    model.on_corrected(Sample{scene.features(truth)}, ins, r);
    return ok ? lin.dim : 0;
  };
  EXPECT_EQ(frame(0.03), 4);
  EXPECT_EQ(frame(0.03), 6);  // committed on the second decided frame
  EXPECT_EQ(model.state(), FloorFeaturesPoseModel::State::kTracking);
  EXPECT_EQ(frame(0.4), 0);  // an outage's worth of uncertainty: lost
  EXPECT_EQ(model.state(), FloorFeaturesPoseModel::State::kLost);
  EXPECT_EQ(frame(0.4), 4);  // acquiring, cell-independent rows only
  EXPECT_EQ(frame(0.03), 4);
  EXPECT_EQ(frame(0.03), 6);  // re-acquired
  model.stop();
  EXPECT_EQ(rep.counter("association_commits"), 2);
  EXPECT_EQ(rep.counter("association_lost_prior_uncertain"), 1);
  ASSERT_FALSE(rep.warnings.empty());
  EXPECT_NE(rep.warnings[0].find("prior_uncertain"), std::string::npos);
}

TEST(FloorFeaturesPose, WrongLabelsFailTheResidualTest) {
  // A heading error the prior says is impossible (2 deg with a 0.05 deg sigma) turns the INS's floor points: the
  // labels of the far nodes come out wrong and the fit's residual chi-square refuses the frame.
  const Scene scene;
  FloorFeaturesPoseModel model = configured(1);
  const NavState truth = truth_at(33.0, Vec3(0.2, 0.3, 2.0));
  const NavState ins = with_error(truth, Vec3(0.0, 0.0, 9.0 * kDegToRad), Vec3::Zero());
  model.prior_covariance(prior(0.02, 0.05));
  Linearization lin;
  EXPECT_EQ(model.linearize(Sample{scene.features(truth)}, ins, lin), Outcome::kAssociationMisfit);
  EXPECT_GT(model.last_fit().residual_chi2, chi_square_quantile(model.last_fit().residual_dof, 0.9999));
}

TEST(FloorFeaturesPose, BadParametersAreRefusedByTheDeclaration) {
  // R = a^2/3 must be positive definite, and the grid must exist: both declared, so the engine names the key.
  const std::string a = param_errors(kFloorFeaturesPoseParams.items, "pixel_noise_px: 0");
  EXPECT_NE(a.find("pixel_noise_px = 0; violated constraint: 0 < pixel_noise_px <= 1000000"), std::string::npos) << a;
  const std::string s = param_errors(kFloorFeaturesPoseParams.items, "grid_spacing_m: -1");
  EXPECT_NE(s.find("grid_spacing_m = -1; violated constraint"), std::string::npos) << s;
  EXPECT_EQ(param_errors(kFloorFeaturesPoseParams.items, model_yaml()), "");
}

}  // namespace
}  // namespace slvnav::slv_models
