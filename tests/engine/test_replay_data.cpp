// Real logs through the program: a raw EuRoC folder named by its sequence folder (the readers find each sensor's
// file by format), and a reference that does not overlap the IMU (or a scored pose channel) in time, refused
// before any method runs, naming both channels and files; a partial overlap is warned. The overlap check is the
// scenario's (scenario.cpp), so `validate`, `run` and `compare` all make it.
#include "test_support.hpp"

#include <boost/filesystem.hpp>
#include "cli_support.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <sys/wait.h>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

using testing::Outcome;

Outcome slvnav(const std::string& args) { return testing::run_slvnav("", args); }

/// A replay of an IMU fixture against tests/engine/data/csv/gt.csv (1.00 to 1.01 s), dead reckoning from an
/// explicit initial state (so nothing but the scoring needs the reference), and a method scoring a pose file.
Outcome replay(const std::string& command, const std::string& imu_file, const std::string& pose_file) {
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-overlap-%%%%%%");
  fs::create_directories(dir);
  const fs::path cfg = dir / "replay.yaml";
  FILE* f = std::fopen(cfg.string().c_str(), "w");
  std::fprintf(f,
               "schema_version: 1\nscenario:\n"
               "  imu: {type: imu_csv, params: {path: %s}}\n"
               "  mocap: {type: mocap_csv, params: {path: %s, format: vicon2gt}}\n"
               "  other: {type: mocap_csv, params: {path: %s, format: vicon2gt}}\n"
               "reference: mocap\nmethods:\n"
               "  dr:\n    propagator: {type: test_propagator}\n    imu: imu\n"
               "    initial_state: {attitude_deg: [0, 0, 0], velocity_m_s: [0, 0, 0], position_m: [0, 0, 1]}\n"
               "  scored: {pose_channel: other}\n",
               testing::data_file("csv/" + imu_file).c_str(), testing::data_file("csv/gt.csv").c_str(),
               testing::data_file("csv/" + pose_file).c_str());
  std::fclose(f);
  const Outcome o = slvnav(command + " " + cfg.string() + " --plugin-path " + testing::plugin_dir("good") + " --out " +
                           (dir / "out").string());
  fs::remove_all(dir);
  return o;
}

class ReferenceOverlap : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(std::string(SLVNAV_BINARY_DIR) + "/plugins/slvnav_csv_io.so")) GTEST_SKIP() << "csv_io not built";
  }
};

TEST_F(ReferenceOverlap, OverlappingStreamsPass) {
  const Outcome o = replay("validate --dry-run", "imu_nan.csv", "gt.csv");
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_EQ(o.output.find("covers only"), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("do not overlap"), std::string::npos) << o.output;
}

TEST_F(ReferenceOverlap, AnImuAfterTheReferenceIsRefusedNamingBoth) {
  for (const char* command : {"validate --dry-run", "compare"}) {
    const Outcome o = replay(command, "imu_later.csv", "gt.csv");
    EXPECT_EQ(o.code, 1) << command << ": " << o.output;
    EXPECT_NE(o.output.find("slvnav: error: method 'dr': its IMU 'imu.imu' (file " + testing::data_file("csv/imu_later.csv") +
                                ") spans [5.000, 5.020] s and the reference 'mocap.pose' (file " +
                                testing::data_file("csv/gt.csv") +
                                ") spans [1.000, 1.010] s (times on the files' clocks): they do not overlap"),
              std::string::npos)
        << command << ": " << o.output;
  }
}

TEST_F(ReferenceOverlap, AScoredPoseChannelOutsideTheReferenceIsRefused) {
  const Outcome o = replay("validate --dry-run", "imu_nan.csv", "gt_later.csv");
  EXPECT_EQ(o.code, 1) << o.output;
  EXPECT_NE(o.output.find("slvnav: error: method 'scored': its pose channel 'other.pose' (file " +
                              testing::data_file("csv/gt_later.csv") + ") spans [5.000, 5.010] s and the reference "
                              "'mocap.pose'"),
            std::string::npos)
      << o.output;
}

TEST_F(ReferenceOverlap, APartialOverlapIsWarned) {
  const Outcome o = replay("validate --dry-run", "imu_partial.csv", "gt.csv");  // IMU 1.00 to 1.05 s, reference to 1.01 s
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("warning: mocap: the reference 'mocap.pose' (file " + testing::data_file("csv/gt.csv") +
                              ") covers only 20 % of method 'dr': its IMU 'imu.imu'"),
            std::string::npos)
      << o.output;
}

TEST_F(ReferenceOverlap, AnEurocSequenceFolderIsReadByPathAlone) {
  // tests/io/data/euroc_seq: 6 IMU rows, 4 ground-truth rows, 4 vicon0 rows (CRLF, sensor.yaml per sensor).
  const std::string seq = std::string(SLVNAV_SOURCE_DIR) + "/tests/io/data/euroc_seq/";  // a trailing slash too
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-euroc-%%%%%%");
  fs::create_directories(dir);
  const fs::path cfg = dir / "euroc.yaml";
  FILE* f = std::fopen(cfg.string().c_str(), "w");
  std::fprintf(f,
               "schema_version: 1\nscenario:\n"
               "  imu: {type: imu_csv, params: {path: %s}}\n"
               "  gt: {type: mocap_csv, params: {path: %s, format: euroc_gt}}\n"
               "  vicon: {type: mocap_csv, params: {path: %smav0, format: vicon0}}\n"
               "reference: gt\nmethods:\n  vicon: {pose_channel: vicon}\n",
               seq.c_str(), seq.c_str(), seq.c_str());
  std::fclose(f);
  const Outcome o = slvnav("validate --dry-run " + cfg.string() + " --out " + (dir / "out").string());
  fs::remove_all(dir);
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("ok (3 scenario nodes producing 14 samples, 1 methods"), std::string::npos) << o.output;
}

TEST_F(ReferenceOverlap, ValidateRefusesWhatRunRefusesAtTheStart) {
  // gt.csv read as `generic` with the pose columns only carries no biases: bias: reference cannot start there.
  // validate --dry-run (which reads the data) must say so with run's message and exit code (1), not ok; bias:
  // given is the way out.
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-start-%%%%%%");
  fs::create_directories(dir);
  auto config = [&](const std::string& name, const std::string& initial) {
    const fs::path cfg = dir / name;
    FILE* f = std::fopen(cfg.string().c_str(), "w");
    std::fprintf(f,
                 "schema_version: 1\nscenario:\n"
                 "  imu: {type: imu_csv, params: {path: %s}}\n"
                 "  mocap: {type: mocap_csv, params: {path: %s, format: generic, skip_header_lines: 1}}\n"
                 "reference: mocap\nmethods:\n"
                 "  dr:\n    propagator: {type: test_propagator}\n    imu: imu\n    initial_state: %s\n",
                 testing::data_file("csv/imu_nan.csv").c_str(), testing::data_file("csv/gt.csv").c_str(),
                 initial.c_str());
    std::fclose(f);
    return cfg.string();
  };
  const std::string plugins = " --plugin-path " + testing::plugin_dir("good") + " --out " + (dir / "out").string();
  const Outcome reference = slvnav("validate --dry-run " + config("reference.yaml", "{bias: reference}") + plugins);
  const Outcome run = slvnav("run " + config("reference.yaml", "{bias: reference}") + plugins);
  const Outcome given = slvnav("validate --dry-run " +
                               config("given.yaml", "{bias: given, gyro_bias_rad_s: [0, 0, 1e-3], "
                                                    "accel_bias_m_s2: [0.1, 0, 0]}") + plugins);
  fs::remove_all(dir);
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_EQ(reference.code, 1) << reference.output;
  for (const Outcome* o : {&run, &reference})
    EXPECT_NE(o->output.find("dr: initial_state.bias is 'reference', but 'mocap.pose' carries no IMU biases (give them "
                                 "with bias: given"),
              std::string::npos) << o->output;
  EXPECT_EQ(given.code, 0) << given.output;
}

}  // namespace
}  // namespace slvnav::engine
