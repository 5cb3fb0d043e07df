// The readers on the real EuRoC V1_01_easy files shipped in config/euroc/V1_01_easy (SLVNAV_EUROC_DIR; its README
// says what each file is). A missing file fails the test: the data are part of the repository.
#include "io_support.hpp"

#include <slvnav_csv_io/imu_csv.hpp>
#include <slvnav_csv_io/mocap_csv.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace slvnav::csv_io {
namespace {

using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingReporter;

std::string euroc_file(const char* name) { return std::string(SLVNAV_EUROC_DIR) + "/" + name; }

bool exists(const std::string& path) { return std::ifstream(path).good(); }

// The EuRoC MAV's IMU x axis points up; this C_sb (rows: body axes in IMU coordinates) makes body z = IMU x.
const std::vector<double> kImuXUp = {0, 0, 1, 0, -1, 0, 1, 0, 0};

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

TEST(EurocReal, ImuLogHasAllRowsAndExactTimestamps) {
  const std::string path = euroc_file("imu0.csv");
  ASSERT_TRUE(exists(path)) << "no EuRoC data at " << path;
  ImuCsvSource source;
  ASSERT_TRUE(source.configure(params_from_yaml(kImuCsvParams, "path: " + path)));
  RecordingReporter reporter;
  std::vector<ImuSample> imu;
  ASSERT_TRUE(source.read(reporter, imu));
  ASSERT_EQ(imu.size(), 29120u);
  EXPECT_EQ(imu.front().t, 1403715273262142976LL);
  EXPECT_TRUE(reporter.warnings.empty());
  for (std::size_t i = 1; i < imu.size(); ++i) {
    ASSERT_GT(imu[i].t, imu[i - 1].t) << "sample " << i;
    // 200 Hz without gaps: every step 5 ms within the log's 0.1 ms timestamp jitter.
    ASSERT_NEAR(static_cast<double>(imu[i].t - imu[i - 1].t), 5e6, 1e5) << "sample " << i;
  }
}

TEST(EurocReal, GravityAgreesWithTheVicon2gtAttitudeInTheBodyFrame) {
  const std::string imu_path = euroc_file("imu0.csv");
  const std::string gt_path = euroc_file("groundtruth_vicon2gt.csv");
  ASSERT_TRUE(exists(imu_path)) << "no EuRoC data at " << imu_path;
  ASSERT_TRUE(exists(gt_path)) << "no EuRoC data at " << gt_path;
  RecordingReporter reporter;

  Params imu_params = params_from_yaml(kImuCsvParams, "path: " + imu_path);
  imu_params.set("sensor_to_body", kImuXUp);
  ImuCsvSource imu_source;
  ASSERT_TRUE(imu_source.configure(imu_params));
  std::vector<ImuSample> imu;
  ASSERT_TRUE(imu_source.read(reporter, imu));

  Params gt_params = params_from_yaml(kMocapCsvParams, "path: " + gt_path + "\nformat: vicon2gt");
  gt_params.set("sensor_to_body", kImuXUp);
  MocapCsvSource gt_source;
  ASSERT_TRUE(gt_source.configure(gt_params));
  std::vector<PoseSample> gt;
  ASSERT_TRUE(gt_source.read(reporter, gt));
  ASSERT_EQ(gt.size(), 2895u);
  ASSERT_EQ(gt.front().t, imu.front().t);  // one clock (README of the data)

  // The MAV rests during the first second: mean specific force in b.
  Vec3 f_b = Vec3::Zero();
  int n = 0;
  for (const ImuSample& s : imu) {
    if (s.t >= imu.front().t + kNanosPerSecond) break;
    f_b += s.accel;
    ++n;
  }
  ASSERT_EQ(n, 200);
  f_b /= n;
  EXPECT_NEAR(f_b.norm(), 9.78, 0.05);

  // Both readers put the same body frame on the data: the tilt of the specific force from +z_b equals the tilt of
  // body z from world up, and f rotated into w by the ground-truth attitude (after its accelerometer bias) is
  // vertical. The data's README measures 0.25-0.35 deg for the latter over rest periods.
  const PoseSample& pose0 = gt.front();
  const Vec3 up_w = Vec3::UnitZ();
  const double tilt_imu = angle_deg(f_b, Vec3::UnitZ());
  const double tilt_gt = angle_deg(pose0.C_bw * Vec3::UnitZ(), up_w);
  EXPECT_NEAR(tilt_imu, tilt_gt, 0.5);
  EXPECT_LT(tilt_gt, 30.0);  // IMU x "mostly up": the MAV stands with the IMU x about 22 deg off vertical
  const Vec3 f_w = pose0.C_bw * (f_b - pose0.bias_accel);
  EXPECT_LT(angle_deg(f_w, up_w), 0.5);
  EXPECT_NEAR(f_w.z(), 9.81, 0.05);
  // The gyro z bias of about 0.077 rad/s lies along IMU z, which is body x after the rotation.
  EXPECT_NEAR(pose0.bias_gyro.x(), 0.077, 0.002);
}

TEST(EurocReal, TumAndVicon2gtAgreeWithinTheDocumentedOffsets) {
  // The shipped TUM file holds the rows of EuRoC's 200 Hz ground truth (groundtruth_tum.txt, 28,712 rows) nearest to
  // each vicon2gt epoch within 1 ms, plus its first row: the same comparisons as the whole file, at 237 kB.
  const std::string tum_path = euroc_file("groundtruth_tum_at_vicon2gt.txt");
  const std::string gt_path = euroc_file("groundtruth_vicon2gt.csv");
  ASSERT_TRUE(exists(tum_path)) << "no EuRoC data at " << tum_path;
  ASSERT_TRUE(exists(gt_path)) << "no EuRoC data at " << gt_path;
  RecordingReporter reporter;
  MocapCsvSource tum_source;
  ASSERT_TRUE(tum_source.configure(params_from_yaml(kMocapCsvParams, "path: " + tum_path + "\nformat: tum")));
  std::vector<PoseSample> tum;
  ASSERT_TRUE(tum_source.read(reporter, tum));
  ASSERT_EQ(tum.size(), 2872u);
  EXPECT_EQ(tum.front().t, 1403715274302140000LL);  // "1403715274.30214" exactly

  MocapCsvSource gt_source;
  ASSERT_TRUE(gt_source.configure(params_from_yaml(kMocapCsvParams, "path: " + gt_path + "\nformat: vicon2gt")));
  std::vector<PoseSample> gt;
  ASSERT_TRUE(gt_source.read(reporter, gt));

  // Compare at every vicon2gt epoch that has a TUM pose within 1 ms: the README states an attitude difference of
  // about 5.5 deg (nearly constant) and about 3 cm RMS in position. A swapped quaternion order would be far off.
  std::size_t j = 0;
  int compared = 0;
  double sum_sq_position = 0.0;
  for (const PoseSample& g : gt) {
    while (j + 1 < tum.size() && tum[j + 1].t <= g.t) ++j;
    const std::size_t k = (j + 1 < tum.size() && tum[j + 1].t - g.t < g.t - tum[j].t) ? j + 1 : j;
    if (std::llabs(tum[k].t - g.t) > 1'000'000) continue;
    const double angle = so3_log(tum[k].C_bw * g.C_bw.transpose()).norm() * kRadToDeg;
    ASSERT_GT(angle, 4.0) << "at t = " << g.t;
    ASSERT_LT(angle, 7.0) << "at t = " << g.t;
    sum_sq_position += (tum[k].p_w - g.p_w).squaredNorm();
    ++compared;
  }
  ASSERT_GT(compared, 2000);
  EXPECT_LT(std::sqrt(sum_sq_position / compared), 0.06);
}

}  // namespace
}  // namespace slvnav::csv_io
