// The readers pointed at a raw EuRoC folder (tests/io/data/euroc_seq: a tiny made-up sequence in EuRoC's layout,
// CRLF like the originals, generated so that vicon0's marker poses with its T_BS are exactly the ground truth's
// IMU poses), sensor.yaml extrinsics, and time_offset_s.
#include "io_support.hpp"

#include <slvnav_csv_io/euroc_layout.hpp>
#include <slvnav_csv_io/imu_csv.hpp>
#include <slvnav_csv_io/mocap_csv.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace slvnav::csv_io {
namespace {

namespace fs = std::filesystem;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingReporter;
using test::data_path;

const std::string kSeq = data_path("euroc_seq");

template <typename Sample, typename Source>
std::vector<Sample> run(Source& source, const Params& p, RecordingReporter& reporter, Status& status) {
  const testing::SourceRun run = testing::run_source(source, p, {});
  status = run.status;
  reporter = run.reporter;
  std::vector<Sample> out;
  for (const auto& [port, sample] : run.out.samples) out.push_back(std::get<Sample>(sample));
  return out;
}

std::vector<ImuSample> read_imu(const Params& p, RecordingReporter& reporter, Status& status) {
  ImuCsvSource source;
  return run<ImuSample>(source, p, reporter, status);
}

std::vector<PoseSample> read_poses(const Params& p, RecordingReporter& reporter, Status& status) {
  MocapCsvSource source;
  return run<PoseSample>(source, p, reporter, status);
}

/// Params of imu_csv (no format: its default, euroc) or, with a format, of mocap_csv for `path`, with further YAML
/// lines.
Params with_path(const std::string& path, const char* format = nullptr, const std::string& yaml = "") {
  if (format == nullptr) return params_from_yaml(kImuCsvParams, "path: " + path + "\n" + yaml);
  return params_from_yaml(kMocapCsvParams, "path: " + path + "\nformat: " + format + "\n" + yaml);
}

/// A scratch folder removed at the end of the test.
struct ScratchDir {
  fs::path dir = fs::temp_directory_path() /
                 ("slvnav-euroc-" + std::to_string(::getpid()) + "-" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
  ScratchDir() { fs::create_directories(dir); }
  ~ScratchDir() { fs::remove_all(dir); }
  std::string write(const std::string& rel, const std::string& text) const {
    const fs::path p = dir / rel;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
};

TEST(EurocFolder, FixtureHasCrlfLineEndsLikeTheOriginals) {
  std::ifstream f(kSeq + "/mav0/imu0/data.csv", std::ios::binary);
  std::string first;
  std::getline(f, first);
  ASSERT_FALSE(first.empty());
  EXPECT_EQ(first.back(), '\r');
}

TEST(EurocFolder, ImuFromSequenceMav0SensorFolderOrFileAlike) {
  RecordingReporter ref_reporter;
  Status status;
  const std::vector<ImuSample> ref = read_imu(with_path(kSeq + "/mav0/imu0/data.csv"), ref_reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(ref.size(), 6u);
  EXPECT_EQ(ref[0].t, 1403715273262142976LL);
  EXPECT_EQ(ref[5].t, 1403715273287142976LL);
  EXPECT_EQ(ref[2].gyro, Vec3(0.0, 0.0175, 0.0775));
  for (const std::string& path : std::vector<std::string>{kSeq, kSeq + "/", kSeq + "/mav0", kSeq + "/mav0/imu0"}) {
    RecordingReporter reporter;
    const std::vector<ImuSample> s = read_imu(with_path(path), reporter, status);
    ASSERT_TRUE(status) << path << ": " << status.message();
    ASSERT_EQ(s.size(), ref.size()) << path;
    for (std::size_t i = 0; i < s.size(); ++i) {
      EXPECT_EQ(s[i].t, ref[i].t);
      EXPECT_EQ(s[i].gyro, ref[i].gyro);
      EXPECT_EQ(s[i].accel, ref[i].accel);
    }
    // imu0/sensor.yaml (T_BS = identity) is found beside the data and applied; nothing to warn about.
    EXPECT_EQ(reporter.counter("sensor_yaml_applied"), 1) << path;
    EXPECT_TRUE(reporter.warnings.empty()) << path;
  }
  ImuCsvSource source;
  ASSERT_TRUE(source.configure(with_path(kSeq)));
  EXPECT_EQ(source.config().path, kSeq + "/mav0/imu0/data.csv");
}

TEST(EurocFolder, FolderWithoutTheSensorNamesWhatWasLookedFor) {
  ImuCsvSource source;
  const Status s = source.configure(with_path(kSeq + "/mav0/state_groundtruth_estimate0"));
  // A sensor folder holds data.csv: that of the wrong sensor is read and fails on its column count...
  ASSERT_TRUE(s) << s.message();
  RecordingReporter reporter;
  std::vector<ImuSample> samples;
  const Status r = source.read(reporter, samples);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("state_groundtruth_estimate0/data.csv:2: expected 7 columns, found 17"),
            std::string::npos)
      << r.message();
  // ... and a folder with no data.csv and no imu0 below it is refused by configure(), naming the key.
  ImuCsvSource other;
  const std::string data_dir = SLVNAV_TEST_DATA_DIR;
  const Status c = other.configure(with_path(data_dir));
  ASSERT_FALSE(c);
  EXPECT_EQ(c.message(), "path: folder '" + data_dir +
                             "' holds no imu0 data: looked for data.csv, imu0/data.csv and mav0/imu0/data.csv in it "
                             "(EuRoC's layout: <sequence>/mav0/imu0/data.csv)");
}

TEST(EurocFolder, GroundTruthFromTheSequenceFolder) {
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> gt = read_poses(with_path(kSeq, "euroc_gt"), reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(gt.size(), 4u);
  EXPECT_EQ(gt[0].t, 1403715273272142976LL);
  EXPECT_TRUE(gt[0].has(PoseSample::kHasVelocity));
  EXPECT_TRUE(gt[0].has(PoseSample::kHasBias));
  EXPECT_EQ(gt[1].p_w, Vec3(0.8796, 2.1405, 0.94780));
  EXPECT_EQ(gt[1].v_w, Vec3(0.2, -0.4, 0.1));
  EXPECT_EQ(reporter.counter("sensor_yaml_applied"), 1);
}

TEST(EurocFolder, Vicon0WithItsTBSGivesTheImuPoseOfTheGroundTruth) {
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> gt = read_poses(with_path(kSeq, "euroc_gt"), reporter, status);
  ASSERT_TRUE(status) << status.message();
  const std::vector<std::string> paths = {kSeq, kSeq + "/mav0", kSeq + "/mav0/vicon0", kSeq + "/mav0/vicon0/data.csv"};
  for (const std::string& path : paths) {
    const std::vector<PoseSample> vicon = read_poses(with_path(path, "vicon0"), reporter, status);
    ASSERT_TRUE(status) << path << ": " << status.message();
    ASSERT_EQ(vicon.size(), gt.size()) << path;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      EXPECT_EQ(vicon[i].t, gt[i].t);
      EXPECT_EQ(vicon[i].flags, 0u);  // vicon0 has neither velocity nor biases
      // The fixture prints 12 digits: agreement to 1e-11 shows rotation and lever arm are both applied.
      EXPECT_LT(so3_log(vicon[i].C_bw * gt[i].C_bw.transpose()).norm(), 1e-11) << path << " row " << i;
      EXPECT_LT((vicon[i].p_w - gt[i].p_w).norm(), 1e-11) << path << " row " << i;
    }
  }
  // Without the sensor.yaml: the markers' own pose, 1.9 rad and 0.145 m (|t_BS|) away from the IMU's.
  RecordingReporter plain;
  const std::vector<PoseSample> markers = read_poses(with_path(kSeq, "vicon0", "sensor_yaml: ignore"), plain, status);
  ASSERT_TRUE(status) << status.message();
  EXPECT_NEAR(so3_log(markers[0].C_bw * gt[0].C_bw.transpose()).norm(), 1.9, 1e-9);
  EXPECT_NEAR((markers[0].p_w - gt[0].p_w).norm(), Vec3(0.06901, -0.02781, -0.12395).norm(), 1e-9);
  EXPECT_EQ(plain.counter("sensor_yaml_applied"), 0);
}

TEST(EurocFolder, SensorToBodyAppliesAfterTBS) {
  // The same sensor_to_body on the IMU and on vicon0 keeps their body frames equal: with T_BS, vicon0's body
  // attitude is the ground truth's with the same sensor_to_body.
  const std::vector<double> imu_x_up = {0, 0, 1, 0, -1, 0, 1, 0, 0};
  Params gp = with_path(kSeq, "euroc_gt");
  gp.set("sensor_to_body", imu_x_up);
  Params vp = with_path(kSeq, "vicon0");
  vp.set("sensor_to_body", imu_x_up);
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> gt = read_poses(gp, reporter, status);
  ASSERT_TRUE(status) << status.message();
  const std::vector<PoseSample> vicon = read_poses(vp, reporter, status);
  ASSERT_TRUE(status) << status.message();
  EXPECT_LT(so3_log(vicon[2].C_bw * gt[2].C_bw.transpose()).norm(), 1e-11);
  EXPECT_LT((vicon[2].p_w - gt[2].p_w).norm(), 1e-11);
}

TEST(EurocFolder, FormatsWithoutAFolderLayoutRefuseAFolder) {
  for (const char* format : {"vicon2gt", "tum", "generic"}) {
    MocapCsvSource source;
    const Status s = source.configure(with_path(kSeq, format));
    ASSERT_FALSE(s) << format;
    EXPECT_EQ(s.message(), "path: '" + kSeq + "' is a folder; format " + format +
                               " needs a file (a folder is read with formats euroc_gt and vicon0, EuRoC's mav0 layout)");
  }
  ImuCsvSource imu;
  const Status s = imu.configure(with_path(kSeq, nullptr, "format: generic"));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(),
            "path: '" + kSeq + "' is a folder; format generic needs a file (a folder is read with format euroc)");
}

TEST(EurocFolder, SensorYamlProblemsNameTheFile) {
  ScratchDir scratch;
  const std::string row = "1000000000,0.1,0.2,0.3,1.0,2.0,9.8\r\n";
  struct Case {
    const char* yaml;
    const char* message;  // after "<file>"
  };
  const Case cases[] = {
      {"%YAML:1.0\nsensor_type: imu\n", ": no T_BS (the sensor's extrinsics in EuRoC's layout); set sensor_yaml: "
                                        "ignore to read the data without it"},
      {"T_BS:\n  rows: 4\n  cols: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\n",
       ": T_BS: expected 16 numbers (4 x 4, row-major), got 12"},
      {"T_BS:\n  rows: 3\n  cols: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\n",
       ": T_BS: expected a 4 x 4 matrix (rows: 4, cols: 4)"},
      {"T_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]\n",
       ": T_BS: the last row is (0, 0, 1, 1), not (0, 0, 0, 1): not a rigid transform"},
      {"T_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]\n",
       ": T_BS rotation: determinant is -1, a reflection; a rotation needs det +1 (flip the sign of one row)"},
      {"T_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, zero, 0, 0, 0, 0, 1]\n", ":2: T_BS: bad conversion"},
      {"T_BS: [1, 0\n", ":2: not readable as YAML: "},
  };
  int k = 0;
  for (const Case& c : cases) {
    const std::string folder = "case" + std::to_string(k++) + "/mav0/imu0/";
    scratch.write(folder + "data.csv", row);
    const std::string yaml = scratch.write(folder + "sensor.yaml", c.yaml);
    ImuCsvSource source;
    const Status s = source.configure(with_path((scratch.dir / folder).string()));
    ASSERT_FALSE(s) << c.yaml;
    EXPECT_EQ(s.message().rfind(yaml + c.message, 0), 0u) << s.message() << "\n  expected: " << yaml + c.message;
    // sensor_yaml: ignore reads the data without it.
    ImuCsvSource plain;
    EXPECT_TRUE(plain.configure(with_path((scratch.dir / folder).string(), nullptr, "sensor_yaml: ignore"))) << c.yaml;
  }
}

TEST(EurocFolder, ImuTranslationIsReportedNotApplied) {
  ScratchDir scratch;
  scratch.write("imu0/data.csv", "1000000000,0.1,0.2,0.3,1.0,2.0,9.8\n1005000000,0.1,0.2,0.3,1.0,2.0,9.8\n");
  const std::string yaml =
      scratch.write("imu0/sensor.yaml", "T_BS:\n  data: [0, -1, 0, 0.1, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
  RecordingReporter reporter;
  Status status;
  const std::vector<ImuSample> s = read_imu(with_path((scratch.dir / "imu0").string()), reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].gyro, Vec3(-0.2, 0.1, 0.3));  // R_BS: 90 deg about z
  EXPECT_EQ(s[0].accel, Vec3(-2.0, 1.0, 9.8));
  ASSERT_EQ(reporter.warnings.size(), 1u);
  EXPECT_EQ(reporter.warnings[0], yaml + ": T_BS translates the IMU by (0.1, 0, 0) m from the body origin; its "
                                         "readings are rotated only (no lever-arm correction)");
}

TEST(EurocFolder, SensorYamlIsOnlyReadBesideAnEurocDataCsv) {
  // Another file in a folder with a sensor.yaml: that sensor.yaml may describe another sensor, so it is not read.
  ScratchDir scratch;
  const std::string file = scratch.write("imu_log.csv", "1000000000,0.1,0.2,0.3,1.0,2.0,9.8\n");
  scratch.write("sensor.yaml", "T_BS:\n  data: [0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
  RecordingReporter reporter;
  Status status;
  const std::vector<ImuSample> s = read_imu(with_path(file), reporter, status);
  ASSERT_TRUE(status) << status.message();
  EXPECT_EQ(s[0].gyro, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(reporter.counter("sensor_yaml_applied"), 0);
}

TEST(EurocFolder, TranslationWithAVelocityColumnIsRefused) {
  ScratchDir scratch;
  scratch.write("state_groundtruth_estimate0/data.csv",
                "1000000000,0,0,1,1,0,0,0,0,0,0,0,0,0,0,0,0\n");
  const std::string yaml = scratch.write("state_groundtruth_estimate0/sensor.yaml",
                                         "T_BS:\n  data: [1, 0, 0, 0.1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
  MocapCsvSource source;
  const Status s = source.configure(with_path(scratch.dir.string(), "euroc_gt"));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message().rfind(yaml + ": T_BS has a translation, and the velocity column would need", 0), 0u)
      << s.message();
}

TEST(MocapTimeOffset, IsAddedToEveryTimestampExactly) {
  for (const double offset : {0.037, -0.080, 1e-9}) {
    Params p = with_path(data_path("vicon2gt.csv"), "vicon2gt");
    p.set("time_offset", offset);
    RecordingReporter reporter;
    Status status;
    const std::vector<PoseSample> poses = read_poses(p, reporter, status);
    ASSERT_TRUE(status) << status.message();
    ASSERT_EQ(poses.size(), 2u);
    const Timestamp shift = std::llround(offset * 1e9);
    EXPECT_EQ(poses[0].t, 1'000'000'000LL + shift) << offset;
    EXPECT_EQ(poses[1].t, 1'050'000'000LL + shift) << offset;
  }
}

TEST(MocapTimeOffset, LeavingTheInt64RangeIsAnError) {
  ScratchDir scratch;
  const std::string file = scratch.write("late.csv", "#t\n9223372036000000000,0,0,1,1,0,0,0\n");
  Params p = with_path(file, "vicon0");
  p.set("time_offset", 10.0);
  RecordingReporter reporter;
  Status status;
  read_poses(p, reporter, status);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(),
            file + ":2: timestamp 9223372036000000000 ns plus time_offset_s leaves the int64 nanosecond range");
}

}  // namespace
}  // namespace slvnav::csv_io
