// Limits on what a reader is given (issue 12 items 5 and 7): a FIFO or a device as an input, a file above the
// input size limit (SLVNAV_MAX_INPUT_BYTES), and an IMU log whose magnitudes say its units are not the declared
// ones. Each is refused, or warned, naming the file.
#include "io_support.hpp"

#include <slvnav_csv_io/imu_csv.hpp>
#include <slvnav_csv_io/mocap_csv.hpp>

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace slvnav::csv_io {
namespace {

namespace fs = std::filesystem;
using slvnav::testing::params_from_yaml;
using slvnav::testing::SourceRun;
using test::data_path;

/// A fresh folder under the temporary directory, removed with the object.
struct TempDir {
  fs::path path = fs::temp_directory_path() / ("slvnav_limits_" + std::to_string(::getpid()) + "_" +
                                               std::to_string(counter()++));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::string file(const std::string& name, const std::string& text) const {
    std::ofstream(path / name, std::ios::binary) << text;
    return (path / name).string();
  }
};

/// Sets an environment variable for one scope.
struct ScopedEnv {
  ScopedEnv(const char* name, const char* value) : name_(name) { ::setenv(name, value, 1); }
  ~ScopedEnv() { ::unsetenv(name_); }
  const char* name_;
};

SourceRun run_imu(const std::string& yaml) {
  ImuCsvSource source;
  return testing::run_source(source, params_from_yaml(kImuCsvParams, yaml), {});
}

TEST(InputLimits, FifoIsRefusedWithoutOpeningIt) {
  TempDir dir;
  const std::string fifo = (dir.path / "imu.csv").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const SourceRun run = run_imu("path: " + fifo);  // opening it would block: no writer ever comes
  ASSERT_FALSE(run.status);
  EXPECT_EQ(run.status.message(), fifo + ": not a regular file (a FIFO): input files are read whole, and a FIFO "
                                         "would block while a device never ends; copy the data to a file");
}

TEST(InputLimits, DeviceIsRefused) {
  const SourceRun run = run_imu("path: /dev/zero");  // read until bad_alloc before
  ASSERT_FALSE(run.status);
  EXPECT_EQ(run.status.message().rfind("/dev/zero: not a regular file (a character device)", 0), 0u)
      << run.status.message();
  MocapCsvSource mocap;
  const SourceRun pose = testing::run_source(mocap, params_from_yaml(kMocapCsvParams, "path: /dev/zero\nformat: vicon2gt"), {});
  ASSERT_FALSE(pose.status);
  EXPECT_NE(pose.status.message().find("/dev/zero: not a regular file"), std::string::npos);
}

TEST(InputLimits, FileAboveTheLimitIsRefusedUnread) {
  const std::string path = data_path("euroc_imu.csv");
  const auto bytes = fs::file_size(path);
  {
    ScopedEnv env("SLVNAV_MAX_INPUT_BYTES", std::to_string(bytes - 1).c_str());
    const SourceRun run = run_imu("path: " + path);
    ASSERT_FALSE(run.status);
    EXPECT_EQ(run.status.message(), path + ": the file is " + std::to_string(bytes) +
                                        " bytes, larger than the limit of " + std::to_string(bytes - 1) +
                                        " bytes for an input file (about 7 bytes of memory per byte read); set "
                                        "SLVNAV_MAX_INPUT_BYTES to read it");
  }
  {
    ScopedEnv env("SLVNAV_MAX_INPUT_BYTES", std::to_string(bytes).c_str());  // the limit itself is allowed
    EXPECT_TRUE(run_imu("path: " + path).status);
  }
  std::uint64_t limit = 0;
  ASSERT_TRUE(input_byte_limit(limit));
  EXPECT_EQ(limit, 256u << 20);  // the default, unset
  for (const char* bad : {"0", "-5", "12k", "99999999999999999999999"}) {
    ScopedEnv env("SLVNAV_MAX_INPUT_BYTES", bad);
    const Status s = input_byte_limit(limit);
    ASSERT_FALSE(s) << bad;
    EXPECT_EQ(s.message(), std::string("SLVNAV_MAX_INPUT_BYTES: '") + bad +
                               "' is not a whole number of at least 1 (the default is 268435456)");
  }
}

/// A generic IMU log of `rows` rows at 100 Hz: t (s), gx gy gz, ax ay az, each row the same values.
std::string imu_log(int rows, const char* values) {
  std::string text;
  for (int i = 0; i < rows; ++i) text += std::to_string(i) + "0000000," + values + "\n";  // i * 10 ms in ns
  return text;
}

TEST(InputLimits, AccelerometerInGIsWarnedWithTheLikelyUnit) {
  TempDir dir;
  const std::string file = dir.file("g.csv", imu_log(150, "0.01,0,0,0,0,1.0"));
  const SourceRun run = run_imu("path: " + file + "\nformat: generic");
  ASSERT_TRUE(run.status) << run.status.message();  // warned, not refused
  EXPECT_EQ(run.reporter.counter("imu_units_implausible"), 1);
  ASSERT_EQ(run.reporter.warnings.size(), 1u);
  EXPECT_EQ(run.reporter.warnings[0], file + ": the median specific force over its first second (lines 1-101) is "
                                             "1 m/s^2, not near gravity's 9.81 (read as m/s^2): the file looks "
                                             "like g (accel_unit: g)");
  // Declared as g, the same file is plausible.
  const SourceRun in_g = run_imu("path: " + file + "\nformat: generic\naccel_unit: g");
  ASSERT_TRUE(in_g.status);
  EXPECT_TRUE(in_g.reporter.warnings.empty());
  // In mg.
  const std::string mg = dir.file("mg.csv", imu_log(10, "0,0,0,0,0,1000"));
  const SourceRun in_mg = run_imu("path: " + mg + "\nformat: generic");
  ASSERT_EQ(in_mg.reporter.warnings.size(), 1u);
  EXPECT_NE(in_mg.reporter.warnings[0].find("the file looks like mg"), std::string::npos);
  // Fewer than 10 rows in the first second are too few to judge (the small fixtures of the reader's tests).
  EXPECT_TRUE(run_imu("path: " + dir.file("few.csv", imu_log(9, "0,0,0,0,0,1000")) + "\nformat: generic")
                  .reporter.warnings.empty());
}

TEST(InputLimits, GyroInDegreesPerSecondIsWarned) {
  TempDir dir;
  const std::string file = dir.file("dps.csv", imu_log(50, "0,0,90,0,0,9.81"));  // a 90 deg/s yaw, read as rad/s
  const SourceRun run = run_imu("path: " + file + "\nformat: generic");
  ASSERT_TRUE(run.status) << run.status.message();
  EXPECT_EQ(run.reporter.counter("imu_units_implausible"), 1);
  ASSERT_EQ(run.reporter.warnings.size(), 1u);
  EXPECT_EQ(run.reporter.warnings[0], file + ": the median angular rate over its first second (lines 1-50) is 90 "
                                             "rad/s, above the 35 rad/s (2000 deg/s) of any vehicle (read as "
                                             "rad/s): is the file in deg/s (gyro_unit: deg_s)?");
  EXPECT_TRUE(run_imu("path: " + file + "\nformat: generic\ngyro_unit: deg_s").reporter.warnings.empty());
}

TEST(InputLimits, RealEurocLogHasPlausibleUnits) {
  const SourceRun run = run_imu("path: " + data_path("euroc_imu.csv"));
  ASSERT_TRUE(run.status);
  EXPECT_EQ(run.reporter.counter("imu_units_implausible"), 0);
}

}  // namespace
}  // namespace slvnav::csv_io
