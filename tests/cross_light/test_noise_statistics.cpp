// Per-frame error statistics against height (docs/math.md §2.9, "recommended selection + gates"): Monte Carlo with a
// fixed seed through the forward model, U(-0.5, 0.5) px noise on the four feature pixels, and the solver. The
// tolerances separate the right noise model from U(-1, 1) (twice the noise) and from Gaussian sigma 0.5 px.
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav/random.hpp>
#include <slvnav_slv_geometry/solver.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace slvnav::cross_light {
namespace {

enum class Noise { kUniform, kUniformTwice, kGaussian };

struct Stats {
  double usable = 0.0;   // fraction of poses with a selected segment
  double rot_rms = 0.0;  // deg
  double co_rms = 0.0;   // m
  double t_rms = 0.0;    // m
};

Stats monte_carlo(double height, Noise noise, std::uint64_t seed) {
  SensorConfig sensor;
  EXPECT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  const ForwardModel model(sensor, FloorPattern::grid(1.0));
  Xoshiro256 rng(seed);
  auto draw = [&]() {
    switch (noise) {
      case Noise::kUniform: return rng.uniform_symmetric(0.5);
      case Noise::kUniformTwice: return rng.uniform_symmetric(1.0);
      case Noise::kGaussian: {  // Box-Muller, sigma 0.5 px
        const double u1 = 1.0 - rng.uniform01(), u2 = rng.uniform01();
        return 0.5 * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
      }
    }
    return 0.0;
  };
  constexpr int kPoses = 4000, kDraws = 10;  // 5x the poses of §2.9, for a steadier RMS
  int usable = 0, n = 0;
  double rot2 = 0.0, co2 = 0.0, t2 = 0.0;
  for (int i = 0; i < kPoses; ++i) {
    const double yaw = rng.uniform_symmetric(kPi);
    const double pitch = rng.uniform_symmetric(10.0 * kDegToRad), roll = rng.uniform_symmetric(10.0 * kDegToRad);
    const Vec3 p(rng.uniform01(), rng.uniform01(), height);
    const CameraPose cam = camera_pose_from_body(sensor, dcm_from_euler(roll, pitch, yaw), p);
    FrameFeatures f;
    if (model.render(cam, nullptr, f) != FrameReason::kOk) continue;
    ++usable;
    const Mat3 C_wc = cam.C_cw.transpose();
    Mat3 C_ow;
    const Vec3 x(f.dir_w.x(), f.dir_w.y(), 0.0), z(0, 0, -1);
    C_ow << x, z.cross(x), z;
    const Mat3 R_true = C_wc * C_ow;
    const Vec3 T_true = C_wc * (f.node_w - cam.p_w);
    for (int k = 0; k < kDraws; ++k) {
      const Vec2 n0(draw(), draw()), n1(draw(), draw()), n2(draw(), draw()), no(draw(), draw());
      SegmentPose s;
      if (solve_frame(sensor, f.p0 + n0, f.p1 + n1, f.p2 + n2, f.o + no, f.x_sign, s) != SolveReason::kOk) continue;
      const double rot = so3_log(s.R_oc * R_true.transpose()).norm() * kRadToDeg;
      rot2 += rot * rot;
      co2 += (s.CO - height) * (s.CO - height);
      t2 += (s.T_oc - T_true).squaredNorm();
      ++n;
    }
  }
  Stats st;
  st.usable = static_cast<double>(usable) / kPoses;
  st.rot_rms = std::sqrt(rot2 / n);
  st.co_rms = std::sqrt(co2 / n);
  st.t_rms = std::sqrt(t2 / n);
  return st;
}

struct TableRow {
  double h, usable, rot, co, t;
};
// docs/math.md §2.9, recommended selection + gates.
constexpr TableRow kTable[] = {{1.0, 0.33, 1.36, 0.0047, 0.0049}, {5.0, 0.72, 5.99, 0.102, 0.080},
                               {10.0, 0.75, 11.08, 0.470, 0.323}};

// A relative band wide enough for a different Monte Carlo draw and small selection details, narrow enough that
// noise x 1.73 (Gaussian sigma 0.5 instead of U(-0.5, 0.5), sigma 0.289) or x 2 fails.
constexpr double kBand = 0.15;

TEST(NoiseStatistics, MatchesTheRecommendedTable) {
  for (const TableRow& row : kTable) {
    const Stats s = monte_carlo(row.h, Noise::kUniform, 2024);
    std::printf("H = %4.1f m: usable %.2f (table %.2f), rot RMS %.2f deg (%.2f), CO RMS %.4f m (%.4f), |T| RMS %.4f m (%.4f)\n",
                row.h, s.usable, row.usable, s.rot_rms, row.rot, s.co_rms, row.co, s.t_rms, row.t);
    EXPECT_NEAR(s.rot_rms / row.rot, 1.0, kBand) << "H = " << row.h;
    EXPECT_NEAR(s.co_rms / row.co, 1.0, kBand) << "H = " << row.h;
    EXPECT_NEAR(s.t_rms / row.t, 1.0, kBand) << "H = " << row.h;
    EXPECT_NEAR(s.usable, row.usable, 0.1) << "H = " << row.h;
  }
}

TEST(NoiseStatistics, WrongNoiseModelsFallOutsideTheBand) {
  for (const TableRow& row : kTable) {
    for (Noise wrong : {Noise::kUniformTwice, Noise::kGaussian}) {
      const Stats s = monte_carlo(row.h, wrong, 2024);
      const bool rot_in = std::abs(s.rot_rms / row.rot - 1.0) <= kBand;
      const bool co_in = std::abs(s.co_rms / row.co - 1.0) <= kBand;
      EXPECT_FALSE(rot_in && co_in) << "H = " << row.h << ": a wrong noise model passes (rot " << s.rot_rms
                                    << ", CO " << s.co_rms << ")";
      EXPECT_FALSE(rot_in) << "H = " << row.h;
    }
  }
}

}  // namespace
}  // namespace slvnav::cross_light
