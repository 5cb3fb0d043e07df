// Unit test of the example plugin, written with the SDK test kit alone (slvnav/testing.hpp): the parameters the
// engine would hand over, the source run on a pose stream, the model on its samples.
#include "baro_height.hpp"

#include <slvnav/testing.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;

/// A 100 Hz pose stream climbing at 0.5 m/s from 1 m, for `seconds`.
std::vector<std::pair<int, slvnav::Sample>> climb(double seconds) {
  std::vector<std::pair<int, slvnav::Sample>> in;
  for (int i = 0; i <= static_cast<int>(seconds * 100); ++i) {
    slvnav::PoseSample p;
    p.t = slvnav::from_seconds(0.01 * i);
    p.p_w = slvnav::Vec3(0.0, 0.0, 1.0 + 0.005 * i);
    in.emplace_back(0, p);
  }
  return in;
}

TEST(BaroHeight, EmitsAtItsRateWithItsBiasAndNoise) {
  baro::BaroHeight source;
  const auto run = slvnav::testing::run_source(
      source, params_from_yaml(baro::kBaroParams, "rate_hz: 5\nnoise_m: 0.2\nbias_m: 3"), climb(100.0));
  ASSERT_TRUE(run.status) << run.status.message();
  const auto h = run.out.of<slvnav::VectorMeasurement>(0);
  ASSERT_EQ(h.size(), 501u);  // 100 s at 5 Hz, the first sample included
  double sum = 0.0, sum2 = 0.0;
  for (const auto& m : h) {
    const double e = m.z[0] - (1.0 + 0.5 * slvnav::to_seconds(m.t)) - 3.0;
    sum += e;
    sum2 += e * e;
    EXPECT_DOUBLE_EQ(m.R(0, 0), 0.04);
  }
  const double mean = sum / h.size(), sd = std::sqrt(sum2 / h.size() - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * 0.2 / std::sqrt(501.0));  // 4 sigma of the mean
  EXPECT_NEAR(sd, 0.2, 0.2 * 4.0 / std::sqrt(2.0 * 501.0));
}

TEST(BaroHeight, TheDeclarationRefusesWhatWouldBreakR) {
  EXPECT_NE(param_errors(baro::kBaroParams, "noise_m: 0").find("noise_m = 0; violated constraint: 0 < noise_m <= 100"),
            std::string::npos);
  EXPECT_NE(param_errors(baro::kBaroParams, "rate_hz: 0").find("rate_hz"), std::string::npos);
  EXPECT_NE(param_errors(baro::kBaroParams, "noise: 1").find("write noise_m"), std::string::npos);  // the unit rule
}

TEST(BaroHeightModel, ObservesTheVerticalPositionError) {
  baro::BaroHeightModel model;
  slvnav::NavState x;
  x.p_w = slvnav::Vec3(1.0, 2.0, 3.0);
  slvnav::VectorMeasurement h;
  h.z.resize(1);
  h.z[0] = 2.75;
  h.R.resize(1, 1);
  h.R(0, 0) = 0.01;
  slvnav::VectorMeasurement two = h;
  two.z.resize(2);
  slvnav::Status st;
  const auto epochs =
      slvnav::testing::run_model(model, params_from_yaml(baro::kModelParams), {{h, x}, {two, x}}, st);
  ASSERT_TRUE(st) << st.message();
  ASSERT_EQ(epochs.size(), 2u);
  ASSERT_EQ(epochs[0].outcome, slvnav::Outcome::kOk);
  EXPECT_EQ(epochs[0].measurement.dim, 1);
  EXPECT_DOUBLE_EQ(epochs[0].measurement.z[0], 0.25);
  EXPECT_EQ(epochs[0].measurement.H(0, slvnav::err::kPos + 2), 1.0);
  EXPECT_EQ(epochs[0].measurement.H.row(0).cwiseAbs().sum(), 1.0);
  EXPECT_DOUBLE_EQ(epochs[0].measurement.R(0, 0), 0.01);  // sigma 0: the sample's own R
  EXPECT_EQ(epochs[1].outcome, slvnav::Outcome::kWrongSample);
}

}  // namespace
