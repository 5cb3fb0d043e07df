// `slvnav time-offset` on the shipped EuRoC V1_01 data (config/euroc/V1_01_easy: the real 200 Hz IMU and the
// 20 Hz vicon2gt reference), with offsets injected through mocap_csv's time_offset_s.
#include <boost/filesystem.hpp>
#include "cli_support.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <sys/wait.h>

namespace {

namespace fs = boost::filesystem;

using slvnav::engine::testing::Outcome;

Outcome run(const std::string& args) { return slvnav::engine::testing::run_slvnav("", args); }

/// A replay of V1_01 with `time_offset_s` on the motion capture, in a scratch folder.
class TimeOffsetCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(std::string(SLVNAV_BINARY_DIR) + "/plugins/slvnav_csv_io.so")) GTEST_SKIP() << "csv_io not built";
    dir_ = fs::temp_directory_path() / fs::unique_path("slvnav-time-offset-%%%%%%");
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string config(double offset_s) {
    const std::string data = std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/V1_01_easy/";
    const fs::path file = dir_ / ("offset_" + std::to_string(offset_s) + ".yaml");
    FILE* f = std::fopen(file.string().c_str(), "w");
    std::fprintf(f,
                 "schema_version: 1\n"
                 "definitions: {imu_to_body: &imu_to_body [0, 0, 1,  0, -1, 0,  1, 0, 0]}\n"
                 "scenario:\n"
                 "  imu: {type: imu_csv, params: {path: %simu0.csv, sensor_to_body: *imu_to_body}}\n"
                 "  mocap: {type: mocap_csv, params: {path: %sgroundtruth_vicon2gt.csv, format: vicon2gt,\n"
                 "                                    sensor_to_body: *imu_to_body, time_offset_s: %.6f}}\n"
                 "reference: mocap\n"
                 "methods:\n"
                 "  m: {pose_channel: mocap}\n",
                 data.c_str(), data.c_str(), offset_s);
    std::fclose(f);
    return file.string();
  }
  /// The printed estimate and its sigma, in ms.
  static bool parse(const std::string& output, double& offset_ms, double& sigma_ms) {
    const std::size_t at = output.find("against 'imu.imu': ");
    if (at == std::string::npos) return false;
    return std::sscanf(output.c_str() + at, "against 'imu.imu': %lf ms +- %lf ms", &offset_ms, &sigma_ms) == 2;
  }
  fs::path dir_;
};

TEST_F(TimeOffsetCli, RecoversInjectedOffsetsOnV1_01) {
  const Outcome none = run("time-offset " + config(0.0));
  ASSERT_EQ(none.code, 0) << none.output;
  double d0 = 0, s0 = 0;
  ASSERT_TRUE(parse(none.output, d0, s0)) << none.output;
  // IMU and vicon2gt share one clock: below 1 ms (the measurement; this estimator finds 0.19 ms).
  EXPECT_LT(std::abs(d0), 1.0) << none.output;
  EXPECT_GT(s0, 0.0);
  EXPECT_LT(s0, 0.5) << none.output;
  for (const double injected_ms : {37.0, -80.0}) {
    const Outcome o = run("time-offset " + config(injected_ms * 1e-3));
    ASSERT_EQ(o.code, 0) << o.output;
    double d = 0, s = 0;
    ASSERT_TRUE(parse(o.output, d, s)) << o.output;
    EXPECT_NEAR(d, injected_ms, 1.0) << o.output;  // "within a few ms": within one
    // What was injected is recovered within the stated uncertainty on top of the data's own offset.
    EXPECT_NEAR(d - d0, injected_ms, 3.0 * s + 0.002) << o.output;  // + the printed rounding
    // The printed correction undoes both: the injection and the data's own offset.
    const std::string key = "set time_offset_s of node 'mocap' to ";
    const std::size_t at = o.output.find(key);
    ASSERT_NE(at, std::string::npos) << o.output;
    EXPECT_NEAR(std::atof(o.output.c_str() + at + key.size()), -d0 * 1e-3, 3e-6) << o.output;
  }
}

TEST_F(TimeOffsetCli, AnOffsetBeyondTheRangeExitsOneWithAWarning) {
  const Outcome o = run("time-offset " + config(0.037) + " --range 0.02");
  EXPECT_EQ(o.code, 1) << o.output;
  EXPECT_NE(o.output.find("WARNING: the best fit lies at the edge of the search range"), std::string::npos) << o.output;
}

TEST_F(TimeOffsetCli, UnknownChannelsAndMisplacedOptionsExitTwo) {
  const Outcome o = run("time-offset " + config(0.0) + " --pose mocapp");
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("--pose: error: no pose channel 'mocapp' in the scenario of"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("(pose channels: mocap.pose)"), std::string::npos) << o.output;
  const Outcome imu = run("time-offset " + config(0.0) + " --imu mocap");
  EXPECT_EQ(imu.code, 2) << imu.output;
  EXPECT_NE(imu.output.find("no imu channel 'mocap'"), std::string::npos) << imu.output;
  EXPECT_EQ(run("run " + config(0.0) + " --pose mocap").code, 2);
  EXPECT_EQ(run("time-offset " + config(0.0) + " --range -1").code, 2);
}

}  // namespace
