// mocap_csv: the four formats, quaternion order and normalisation, the sensor_to_body frame change, flags.
#include "io_support.hpp"

#include <slvnav_csv_io/mocap_csv.hpp>

#include <gtest/gtest.h>

namespace slvnav::csv_io {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingReporter;
using test::data_path;

/// mocap_csv's Params as the engine hands them for `file` (in tests/io/data) in `format`, and further YAML lines.
Params mocap_params(const std::string& file, const std::string& format, const std::string& yaml = "") {
  return params_from_yaml(kMocapCsvParams, "path: " + data_path(file) + "\nformat: " + format + "\n" + yaml);
}

std::vector<PoseSample> read_poses(const Params& p, RecordingReporter& reporter, Status& status) {
  MocapCsvSource source;
  const testing::SourceRun run = testing::run_source(source, p, {});
  status = run.status;
  reporter = run.reporter;
  std::vector<PoseSample> out;
  for (const auto& [port, sample] : run.out.samples) {
    EXPECT_EQ(port, 0);
    out.push_back(std::get<PoseSample>(sample));
  }
  return out;
}

double max_abs(const Mat3& m) { return m.cwiseAbs().maxCoeff(); }

// Hamilton quaternion (w, x, y, z) -> DCM, written out from the textbook formula, independent of Eigen.
Mat3 hamilton_dcm(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  Mat3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

TEST(MocapCsv, ReadsVicon2gtWithVelocityAndBias) {
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> poses = read_poses(mocap_params("vicon2gt.csv", "vicon2gt"), reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].t, 1'000'000'000LL);
  EXPECT_EQ(poses[1].t, 1'050'000'000LL);
  EXPECT_TRUE(poses[0].has(PoseSample::kHasVelocity));
  EXPECT_TRUE(poses[0].has(PoseSample::kHasBias));
  EXPECT_FALSE(poses[0].has(PoseSample::kHasRates));
  // q = (2, 0, 0, 2) is 90 deg about z once normalised.
  EXPECT_LT(max_abs(poses[0].C_bw - rot_z(kPi / 2)), 1e-15);
  EXPECT_LT(max_abs(poses[1].C_bw - Mat3::Identity()), 1e-15);
  EXPECT_EQ(poses[0].p_w, Vec3(1.0, 2.0, 3.0));
  EXPECT_EQ(poses[0].v_w, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(poses[1].bias_gyro, Vec3(0.04, 0.05, 0.06));
  EXPECT_EQ(poses[1].bias_accel, Vec3(0.4, 0.5, 0.6));
}

TEST(MocapCsv, SensorToBodyChangesAttitudeAndBiasesButNotVelocity) {
  Params p = mocap_params("vicon2gt.csv", "vicon2gt");
  p.set("sensor_to_body", std::vector<double>{0, 0, 1, 0, -1, 0, 1, 0, 0});  // body z = sensor x
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> poses = read_poses(p, reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(poses.size(), 2u);
  // Body z is sensor x, which the file's 90 deg yaw turns to world y; body x is sensor z, still world z.
  EXPECT_LT((poses[0].C_bw * Vec3::UnitZ() - Vec3::UnitY()).norm(), 1e-15);
  EXPECT_LT((poses[0].C_bw * Vec3::UnitX() - Vec3::UnitZ()).norm(), 1e-15);
  EXPECT_NEAR(poses[0].C_bw.determinant(), 1.0, 1e-15);
  EXPECT_EQ(poses[0].v_w, Vec3(0.1, 0.2, 0.3));
  EXPECT_LT((poses[0].bias_gyro - Vec3(0.03, -0.02, 0.01)).norm(), 1e-17);
  EXPECT_LT((poses[0].bias_accel - Vec3(0.3, -0.2, 0.1)).norm(), 1e-16);
  // Same rotation as imu_csv applies: a sensor vector v_s seen in world through either path agrees.
  const Vec3 v_s(0.3, -1.2, 2.0);
  const Mat3 C_sw = rot_z(kPi / 2);
  Mat3 C_sb;
  C_sb << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  EXPECT_LT((poses[0].C_bw * (C_sb * v_s) - C_sw * v_s).norm(), 1e-15);
}

TEST(MocapCsv, ReadsEurocGroundTruth) {
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> poses = read_poses(mocap_params("euroc_gt.csv", "euroc_gt"), reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].t, 1403715274302142976LL);
  EXPECT_EQ(poses[1].t, 1403715274307142912LL);
  EXPECT_TRUE(poses[0].has(PoseSample::kHasVelocity));
  EXPECT_TRUE(poses[0].has(PoseSample::kHasBias));
  EXPECT_LT(max_abs(poses[0].C_bw - hamilton_dcm(0.060514, -0.828459, -0.058956, -0.553641)), 1e-14);
  EXPECT_EQ(poses[0].p_w, Vec3(0.878612, 2.142470, 0.947262));
  EXPECT_EQ(poses[1].v_w, Vec3(0.009084, -0.014859, -0.001982));
  EXPECT_EQ(poses[0].bias_gyro, Vec3(-0.002229, 0.020700, 0.076350));
  EXPECT_EQ(poses[0].bias_accel, Vec3(-0.012492, 0.547666, 0.069073));
}

TEST(MocapCsv, ReadsTumWithExactSecondsAndXyzwOrder) {
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> poses = read_poses(mocap_params("tum.txt", "tum"), reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[0].t, 1403715274302140000LL);
  EXPECT_EQ(poses[1].t, 1403715274307140000LL);
  EXPECT_EQ(poses[2].t, 1403715274312145000LL);  // .3121449995 s rounds half away from zero
  EXPECT_EQ(poses[0].flags, 0u);
  EXPECT_EQ(poses[0].p_w, Vec3(0.878612, 2.142470, 0.947262));
  // The same pose as the EuRoC file's first row, whose quaternion is written w first (1e-14: round-off of two
  // independent quaternion-to-DCM evaluations).
  EXPECT_LT(max_abs(poses[0].C_bw - hamilton_dcm(0.060514, -0.828459, -0.058956, -0.553641)), 1e-14);
  EXPECT_LT(max_abs(poses[2].C_bw - rot_z(kPi / 2)), 1e-8);
  EXPECT_EQ(poses[2].p_w, Vec3(1, 2, 3));
}

TEST(MocapCsv, ReadsGenericColumnMap) {
  const Params p = mocap_params("generic_pose.csv", "generic",
                                "columns: qx=0,qy=1,qz=2,qw=3,t=4,px=5,py=6,pz=7,vx=8,vy=9,vz=10\n"
                                "delimiter: semicolon\n"
                                "time_unit: s\n"
                                "skip_header_lines: 1");
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> poses = read_poses(p, reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].t, 10'500'000'000LL);
  EXPECT_EQ(poses[1].t, 10'750'000'000LL);
  EXPECT_EQ(poses[0].flags, static_cast<std::uint32_t>(PoseSample::kHasVelocity));
  EXPECT_LT(max_abs(poses[0].C_bw - Mat3::Identity()), 1e-15);
  EXPECT_LT(max_abs(poses[1].C_bw - rot_z(kPi / 4)), 1e-10);
  EXPECT_EQ(poses[1].p_w, Vec3(4, 5, 6));
  EXPECT_EQ(poses[1].v_w, Vec3(0.4, 0.5, 0.6));
}

TEST(MocapCsv, GenericOptionalGroupsAreAllOrNothing) {
  MocapCsvSource source;
  Status s = source.configure(
      mocap_params("generic_pose.csv", "generic", "columns: qx=0,qy=1,qz=2,qw=3,t=4,px=5,py=6,pz=7,vx=8,vy=9"));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "columns: velocity needs all of vx, vy, vz or none");
  s = source.configure(mocap_params("generic_pose.csv", "generic", "columns: qx=0,qy=1,qz=2,t=4,px=5,py=6,pz=7"));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "columns: missing column(s) qw");
}

TEST(MocapCsv, FormatIsRequired) {
  // Declared without a default (no format is more likely than another): the engine refuses a node without it.
  const std::string errors = param_errors(kMocapCsvParams, "path: " + data_path("vicon2gt.csv"));
  EXPECT_NE(errors.find("missing required parameter 'format'"), std::string::npos) << errors;
  EXPECT_EQ(param_errors(kMocapCsvParams, "path: " + data_path("vicon2gt.csv") + "\nformat: vicon2gt"), "");
}

TEST(MocapCsv, UnknownFormatIsRefusedByTheDeclaration) {
  const std::string errors = param_errors(kMocapCsvParams, "path: " + data_path("tum.txt") + "\nformat: tum_rgbd");
  EXPECT_NE(errors.find("format: 'tum_rgbd' is not one of euroc_gt, vicon0, vicon2gt, tum, generic"),
            std::string::npos)
      << errors;
}

TEST(MocapCsv, ZeroQuaternionIsAnError) {
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> poses = read_poses(mocap_params("zero_quat.csv", "vicon2gt"), reporter, status);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(), data_path("zero_quat.csv") + ":3: quaternion (qw, qx, qy, qz) has zero norm");
  EXPECT_TRUE(poses.empty());
}

TEST(MocapCsv, AQuaternionWithHugeComponentsIsStillItsRotation) {
  // (qx, qy, qz, qw) = (-1e300, 1e-300, 0, 1e300): its squares overflow, its rotation is 90 deg about -x.
  RecordingReporter reporter;
  Status status;
  const std::vector<PoseSample> poses = read_poses(mocap_params("huge_quat.txt", "tum"), reporter, status);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(poses.size(), 2u);
  const Mat3 expected = Eigen::AngleAxisd(-std::acos(0.0), Vec3::UnitX()).toRotationMatrix();
  EXPECT_LT((poses[1].C_bw - expected).norm(), 1e-15) << poses[1].C_bw;
}

TEST(MocapCsv, WrongFormatShowsAsAColumnCount) {
  // A TUM file read as vicon2gt: the first data row has one comma-separated field.
  RecordingReporter reporter;
  Status status;
  read_poses(mocap_params("tum.txt", "vicon2gt"), reporter, status);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(), data_path("tum.txt") + ":2: expected 17 columns, found 1");
}

TEST(MocapCsv, MissingFileIsAnError) {
  const std::string missing = data_path("no_such_file.txt");
  // The engine refuses a path that does not exist when it reads the configuration ...
  const std::string errors = param_errors(kMocapCsvParams, "path: " + missing + "\nformat: tum");
  EXPECT_NE(errors.find("path: file '" + missing + "' does not exist"), std::string::npos) << errors;
  // ... and a file gone by the time the source reads it is the source's error.
  Params p = mocap_params("tum.txt", "tum");
  p.set("path", missing);
  RecordingReporter reporter;
  Status status;
  read_poses(p, reporter, status);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(), missing + ": cannot open: No such file or directory");
}

}  // namespace
}  // namespace slvnav::csv_io
