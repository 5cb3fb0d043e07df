// The real flight end to end on its first 40 s (config/euroc/v1_01_compare.yaml: the real ADIS16448 IMU, the real
// vicon2gt motion capture, structured light synthesised at its poses, initial biases and IMU noise from the rest
// segment): margins that a broken reader, frame convention, simulator, model, filter or initialisation cannot pass.
// Scored after the first 5 s (the rest segment and the first frames), as the README's table.
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/graph.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

namespace slvnav::engine {
namespace {

struct After {  // RMSE per channel and mean NEES, after t0
  std::array<double, kNumErrorChannels> rmse{};
  double nees_att = 0.0, nees_pos = 0.0;
};

After after(const Evaluation& e, Timestamp t0) {
  After a;
  std::size_t n = 0, m = 0;
  for (const ErrorSample& s : e.series) {
    if (s.t < t0) continue;
    ++n;
    for (int c = 0; c < kNumErrorChannels; ++c) a.rmse[static_cast<std::size_t>(c)] += s.e[static_cast<std::size_t>(c)] * s.e[static_cast<std::size_t>(c)];
    if (s.nees_att >= 0.0) {
      ++m;
      a.nees_att += s.nees_att;
      a.nees_pos += s.nees_pos;
    }
  }
  for (double& r : a.rmse) r = n ? std::sqrt(r / static_cast<double>(n)) : 0.0;
  if (m) {
    a.nees_att /= static_cast<double>(m);
    a.nees_pos /= static_cast<double>(m);
  }
  return a;
}

class RealFlight : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    registry_ = new PluginRegistry;
    registry_->add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
    RunPlan plan = build_plan(std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/v1_01_compare.yaml", *registry_);
    plan.duration_s = 40.0;
    std::vector<int> chosen;
    for (std::size_t i = 0; i < plan.methods.size(); ++i) {
      for (const char* name : {"ins_only", "mocap_aided", "segment_wide", "features_wide", "features_wide_mount"})
        if (plan.methods[i].name == name) chosen.push_back(static_cast<int>(i));
    }
    ASSERT_EQ(chosen.size(), 5u);
    const ComparisonResult r = run_comparison(plan, *registry_, chosen, 2);
    const Timestamp t0 = r.scenario.t0 + from_seconds(5.0);  // t0: the earliest sample
    ASSERT_EQ(r.evaluations.size(), chosen.size());  // results in the order of `chosen`
    for (std::size_t j = 0; j < chosen.size(); ++j) {
      const std::string& name = plan.methods[static_cast<std::size_t>(chosen[j])].name;
      scores_[name] = after(r.evaluations[j], t0);
      std::size_t formed = 0, accepted = 0;
      for (const auto& u : r.methods[j].updates) {
        formed += u.formed;
        accepted += u.result.accepted;
      }
      accepted_[name] = formed ? static_cast<double>(accepted) / static_cast<double>(formed) : -1.0;
      const After& a = scores_[name];
      std::printf("%-20s %.4f %.4f %.4f deg  %.2f %.2f %.2f mm  NEES %.2f %.2f  accepted %.3f\n", name.c_str(),
                  a.rmse[0], a.rmse[1], a.rmse[2], 1e3 * a.rmse[3], 1e3 * a.rmse[4], 1e3 * a.rmse[5], a.nees_att,
                  a.nees_pos, accepted_[name]);
    }
  }
  static void TearDownTestSuite() { delete registry_; }
  static PluginRegistry* registry_;
  static std::map<std::string, After> scores_;
  static std::map<std::string, double> accepted_;
};
PluginRegistry* RealFlight::registry_ = nullptr;
std::map<std::string, After> RealFlight::scores_;
std::map<std::string, double> RealFlight::accepted_;

TEST_F(RealFlight, InsOnlyDriftsByMetres) {
  const After& a = scores_.at("ins_only");
  EXPECT_GT(std::hypot(a.rmse[3], a.rmse[4]), 1.0);
}

TEST_F(RealFlight, AllFeatureModelIsSubCentidegreeAndMillimetric) {
  // Measured on 145 s over 3 seeds: 0.021-0.025 deg and 0.4-0.8 mm; on this 40 s piece about the same.
  const After& a = scores_.at("features_wide");
  for (int c = 0; c < 3; ++c) EXPECT_LT(a.rmse[static_cast<std::size_t>(c)], 0.04) << kErrorChannelNames[c];
  for (int c = 3; c < 6; ++c) EXPECT_LT(a.rmse[static_cast<std::size_t>(c)], 0.002) << kErrorChannelNames[c];
  // Consistent: NEES of 3 dof well inside a factor of two (an R or Q off by 4x in variance fails).
  EXPECT_GT(a.nees_att, 1.5);
  EXPECT_LT(a.nees_att, 6.0);
  EXPECT_GT(a.nees_pos, 1.5);
  EXPECT_LT(a.nees_pos, 6.0);
  EXPECT_GT(accepted_.at("features_wide"), 0.99);
  // Far below INS only.
  EXPECT_LT(std::hypot(a.rmse[3], a.rmse[4]) * 1000.0, std::hypot(scores_.at("ins_only").rmse[3], scores_.at("ins_only").rmse[4]));
}

TEST_F(RealFlight, AnUnknownMountingErrorPassesIntoTheAttitude) {
  // The head is turned 0.1 deg about each level axis; the model does not know it, so roll and pitch carry it while
  // heading and position stay as without it.
  const After& a = scores_.at("features_wide_mount");
  EXPECT_GT(a.rmse[0], 0.07);
  EXPECT_LT(a.rmse[0], 0.13);
  EXPECT_GT(a.rmse[1], 0.07);
  EXPECT_LT(a.rmse[1], 0.13);
  EXPECT_LT(a.rmse[2], 0.04);
  EXPECT_LT(std::hypot(a.rmse[3], a.rmse[4]), 0.003);
  EXPECT_GT(a.nees_att, 10.0);  // and the filter's covariance cannot know it
}

TEST_F(RealFlight, TheOneSegmentModelAndMotionCaptureAidingHoldCentimetres) {
  const After& s = scores_.at("segment_wide");
  EXPECT_LT(std::hypot(s.rmse[3], s.rmse[4]), 0.05);
  EXPECT_LT(s.rmse[5], 0.02);
  EXPECT_GT(accepted_.at("segment_wide"), 0.95);
  const After& m = scores_.at("mocap_aided");
  EXPECT_LT(std::hypot(m.rmse[3], m.rmse[4]), 0.01);
  EXPECT_LT(m.rmse[0], 0.1);
  EXPECT_GT(accepted_.at("mocap_aided"), 0.99);
}

}  // namespace
}  // namespace slvnav::engine
