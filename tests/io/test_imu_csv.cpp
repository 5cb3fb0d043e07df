// imu_csv: formats, units, frames, the bad-row policy and the message each bad file must produce.
#include "io_support.hpp"

#include <slvnav_csv_io/imu_csv.hpp>

#include <gtest/gtest.h>

namespace slvnav::csv_io {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::SourceRun;
using test::data_path;

constexpr double kStandardGravity = 9.80665;  // written out here independently of the plugin

/// imu_csv's Params as the engine hands them for `file` (in tests/io/data) and the further YAML lines `yaml`.
Params imu_params(const std::string& file, const std::string& yaml = "") {
  return params_from_yaml(kImuCsvParams, "path: " + data_path(file) + "\n" + yaml);
}

Params euroc_params(const std::string& file) { return imu_params(file, "format: euroc"); }

SourceRun read(const Params& p) {
  ImuCsvSource source;
  return testing::run_source(source, p, {});
}

std::vector<ImuSample> imu_samples(const RecordingEmitter& emitter) {
  std::vector<ImuSample> out;
  for (const auto& [port, sample] : emitter.samples) {
    EXPECT_EQ(port, 0);
    out.push_back(std::get<ImuSample>(sample));
  }
  return out;
}

TEST(ImuCsv, ReadsEurocFormat) {
  const SourceRun run = read(euroc_params("euroc_imu.csv"));
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<ImuSample> s = imu_samples(run.out);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1403715273262142976LL);
  EXPECT_EQ(s[1].t, 1403715273267142912LL);
  EXPECT_EQ(s[2].t, 1403715273272143104LL);
  EXPECT_EQ(s[0].gyro, Vec3(-0.0020943951023931952, 0.017453292519943295, 0.07749261878854824));
  EXPECT_EQ(s[2].accel, Vec3(9.0384624166666665, 0.14709974999999997, -3.6693215416666662));
  EXPECT_TRUE(run.reporter.warnings.empty());
  EXPECT_TRUE(run.reporter.counters.empty());
}

TEST(ImuCsv, RotatesIntoTheBodyFrame) {
  // C_sb with body z = sensor x, body y = -sensor y, body x = sensor z (the EuRoC MAV's IMU x points up).
  Params p = euroc_params("euroc_imu.csv");
  p.set("sensor_to_body", std::vector<double>{0, 0, 1, 0, -1, 0, 1, 0, 0});
  const SourceRun run = read(p);
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<ImuSample> s = imu_samples(run.out);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_DOUBLE_EQ(s[0].gyro.x(), 0.07749261878854824);
  EXPECT_DOUBLE_EQ(s[0].gyro.y(), -0.017453292519943295);
  EXPECT_DOUBLE_EQ(s[0].gyro.z(), -0.0020943951023931952);
  EXPECT_DOUBLE_EQ(s[0].accel.x(), -3.6938381666666662);
  EXPECT_DOUBLE_EQ(s[0].accel.y(), -0.13075533333333333);
  EXPECT_DOUBLE_EQ(s[0].accel.z(), 9.0874956666666655);
}

// generic_imu.csv's layout: columns in another order, ms, deg/s and g, a header line.
const char* const kGenericDegreesAndG =
    "format: generic\n"
    "columns: t=3, gx=6, gy=5, gz=4, ax=0, ay=1, az=2\n"
    "time_unit: ms\n"
    "gyro_unit: deg_s\n"
    "accel_unit: g\n"
    "skip_header_lines: 1";

TEST(ImuCsv, ReadsGenericColumnsWithDegreesAndG) {
  const SourceRun run = read(imu_params("generic_imu.csv", kGenericDegreesAndG));
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<ImuSample> s = imu_samples(run.out);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1'000'500'000LL);
  EXPECT_EQ(s[1].t, 1'010'500'000LL);
  EXPECT_EQ(s[2].t, 1'020'000'001LL);
  const double d2r = std::acos(-1.0) / 180.0;
  EXPECT_DOUBLE_EQ(s[0].gyro.x(), 1.0 * d2r);
  EXPECT_DOUBLE_EQ(s[0].gyro.y(), -2.0 * d2r);
  EXPECT_DOUBLE_EQ(s[0].gyro.z(), 3.0 * d2r);
  EXPECT_DOUBLE_EQ(s[2].gyro.x(), std::acos(-1.0));
  EXPECT_DOUBLE_EQ(s[2].gyro.z(), -std::acos(-1.0) / 2.0);
  EXPECT_DOUBLE_EQ(s[0].accel.x(), 0.01 * kStandardGravity);
  EXPECT_DOUBLE_EQ(s[0].accel.y(), -0.02 * kStandardGravity);
  EXPECT_DOUBLE_EQ(s[0].accel.z(), kStandardGravity);
  EXPECT_DOUBLE_EQ(s[2].accel.z(), 1.01 * kStandardGravity);
}

TEST(ImuCsv, AReadingThatOverflowsInSiUnitsIsABadRow) {
  // 1e308 g is finite in the file and infinite in m/s^2: never emitted as inf. A bad row like a NaN: with
  // on_bad_row: skip (the default) dropped, counted and warned with its line, its step then judged as a gap; with
  // error, refused with its line.
  const std::string message = data_path("overflow_g.csv") +
                              ":3: specific force (ax, ay, az) overflows the double range after the unit "
                              "conversion and sensor_to_body: no sensor reads that much";
  const SourceRun skipped = read(imu_params("overflow_g.csv", kGenericDegreesAndG));
  ASSERT_TRUE(skipped.status) << skipped.status.message();
  const std::vector<ImuSample> samples = imu_samples(skipped.out);
  ASSERT_EQ(samples.size(), 5u);  // lines 2 and 4-7
  for (const ImuSample& s : samples) EXPECT_TRUE(s.gyro.allFinite() && s.accel.allFinite());
  EXPECT_EQ(samples[1].t - samples[0].t, 20'000'000);
  EXPECT_EQ(skipped.reporter.counter("rows_rejected_nonfinite"), 1);
  EXPECT_EQ(skipped.reporter.counter("imu_gaps"), 1);  // the skipped row's 20 ms step, twice the others' 10 ms
  ASSERT_FALSE(skipped.reporter.warnings.empty());
  EXPECT_EQ(skipped.reporter.warnings.front(), message + "; row skipped");

  const SourceRun refused =
      read(imu_params("overflow_g.csv", std::string(kGenericDegreesAndG) + "\non_bad_row: error"));
  ASSERT_FALSE(refused.status);
  EXPECT_EQ(refused.status.message(), message + " (on_bad_row: error; use skip to drop such rows)");
  EXPECT_TRUE(refused.out.samples.empty());
}

TEST(ImuCsv, GenericWithoutSkippingTheHeaderSaysWhy) {
  const SourceRun run =
      read(imu_params("generic_imu.csv", "format: generic\ncolumns: t=3,gx=6,gy=5,gz=4,ax=0,ay=1,az=2"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("generic_imu.csv") +
                             ":1: column t (index 3): 'time_ms' is not a decimal timestamp (digits with an optional "
                             "fraction, no exponent) (a header line? start it with '#' or set skip_header_lines)");
  EXPECT_TRUE(run.out.samples.empty());
}

TEST(ImuCsv, GenericRowShorterThanTheMapIsAnError) {
  const SourceRun run = read(imu_params("generic_imu.csv",
                                        "format: generic\n"
                                        "columns: t=3,gx=6,gy=5,gz=4,ax=0,ay=1,az=8\n"  // the file has 8 columns, 0..7
                                        "time_unit: ms\n"
                                        "skip_header_lines: 1"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("generic_imu.csv") + ":2: expected at least 9 columns, found 8");
}

TEST(ImuCsv, GenericColumnMapErrorsNameTheKey) {
  struct Case {
    const char* columns;
    const char* message;
  };
  const Case cases[] = {
      {"t=0,gx=1,gy=2,gz=3,ax=4,ay=5", "columns: missing column(s) az"},
      {"t=0,gx=1,gy=2,gz=3,ax=4,ay=5,az=6,wz=7",
       "columns: unknown column name 'wz' (known: t, gx, gy, gz, ax, ay, az)"},
      {"t=0,gx=1,gy=2,gz=3,ax=4,ay=5,az=5", "columns: column index 5 is used twice (az)"},
      {"t=0,gx=1,gy=2,gz=3,ax=4,ay=5,az=x", "columns: column az: 'x' is not a 0-based column index in [0, 63]"},
      {"t=0,gx=1,gy=2,gz=3,ax=4,ay=5,az", "columns: entry 'az' is not name=index"},
  };
  for (const Case& c : cases) {
    ImuCsvSource source;
    const Status s =
        source.configure(imu_params("generic_imu.csv", std::string("format: generic\ncolumns: ") + c.columns));
    ASSERT_FALSE(s) << c.columns;
    EXPECT_EQ(s.message(), c.message);
  }
}

TEST(ImuCsv, SensorToBodyMustBeARotation) {
  ImuCsvSource source;
  Params p = euroc_params("euroc_imu.csv");
  p.set("sensor_to_body", std::vector<double>{1, 0, 0, 0, 1, 0, 0, 0, 1.01});
  Status s = source.configure(p);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(),
            "sensor_to_body: not a rotation matrix: max |C C^T - I| = 0.0201 exceeds 1e-4 (rows must be "
            "orthonormal unit vectors)");
  p.set("sensor_to_body", std::vector<double>{0, 0, 1, 0, 1, 0, 1, 0, 0});  // swaps x and z: a reflection
  s = source.configure(p);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(),
            "sensor_to_body: determinant is -1, a reflection; a rotation needs det +1 (flip the sign of one row)");
  // Typed-in digits of a 45 deg rotation pass and are projected onto SO(3).
  p.set("sensor_to_body", std::vector<double>{0.70711, -0.70711, 0, 0.70711, 0.70711, 0, 0, 0, 1});
  ASSERT_TRUE(source.configure(p));
  const Mat3& C = source.config().C_sb;
  EXPECT_NEAR((C * C.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff(), 0.0, 1e-15);
  EXPECT_NEAR(C(0, 0), std::sqrt(0.5), 1e-12);
}

TEST(ImuCsv, PathIsRequired) {
  // Declared without a default: the engine refuses a node without it, before the source is configured.
  const std::string errors = param_errors(kImuCsvParams, "format: euroc");
  EXPECT_NE(errors.find("missing required parameter 'path'"), std::string::npos) << errors;
  EXPECT_EQ(param_errors(kImuCsvParams, "path: " + data_path("euroc_imu.csv")), "");
}

TEST(ImuCsv, MissingColumnIsAnError) {
  const SourceRun run = read(euroc_params("missing_column.csv"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("missing_column.csv") + ":4: expected 7 columns, found 5");
  EXPECT_TRUE(run.out.samples.empty());  // nothing half-emitted
}

TEST(ImuCsv, NonNumericFieldNamesTheColumn) {
  const SourceRun run = read(euroc_params("non_numeric.csv"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("non_numeric.csv") + ":3: column w_RS_S_y (index 2): 'abc' is not a number");
}

TEST(ImuCsv, NonFiniteRowsAreSkippedCountedAndWarned) {
  const SourceRun run = read(euroc_params("nan.csv"));
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<ImuSample> s = imu_samples(run.out);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1000);
  EXPECT_EQ(s[1].t, 3000);
  EXPECT_EQ(s[2].t, 5000);
  EXPECT_EQ(run.reporter.counter("rows_rejected_nonfinite"), 2);
  ASSERT_EQ(run.reporter.warnings.size(), 2u);
  const std::string file = data_path("nan.csv");
  EXPECT_EQ(run.reporter.warnings[0], file + ":3: column a_RS_S_x (index 4) is not finite ('nan'); row skipped");
  EXPECT_EQ(run.reporter.warnings[1], file + ":5: column w_RS_S_z (index 3) is not finite ('inf'); row skipped");
}

TEST(ImuCsv, NonFiniteRowFailsInErrorMode) {
  const SourceRun run = read(imu_params("nan.csv", "format: euroc\non_bad_row: error"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("nan.csv") +
                             ":3: column a_RS_S_x (index 4) is not finite ('nan') (on_bad_row: error; use skip to "
                             "drop such rows)");
  EXPECT_TRUE(run.out.samples.empty());
  EXPECT_TRUE(run.reporter.counters.empty());
}

TEST(ImuCsv, BackwardsTimestampIsSkippedOrFatal) {
  const std::string file = data_path("backwards.csv");
  {
    const SourceRun run = read(euroc_params("backwards.csv"));
    ASSERT_TRUE(run.status) << run.status.message();
    const std::vector<ImuSample> s = imu_samples(run.out);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[2].t, 3000);
    EXPECT_EQ(run.reporter.counter("rows_rejected_backwards"), 1);
    ASSERT_EQ(run.reporter.warnings.size(), 1u);
    EXPECT_EQ(run.reporter.warnings[0],
              file + ":4: timestamp 1500 ns goes backwards (previous row, line 3, has 2000 ns); row skipped");
  }
  const SourceRun run = read(imu_params("backwards.csv", "format: euroc\non_bad_row: error"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), file +
                             ":4: timestamp 1500 ns goes backwards (previous row, line 3, has 2000 ns) (on_bad_row: "
                             "error; use skip to drop such rows)");
}

TEST(ImuCsv, RepeatedTimestampIsSkippedOrFatal) {
  const std::string file = data_path("repeated.csv");
  {
    const SourceRun run = read(euroc_params("repeated.csv"));
    ASSERT_TRUE(run.status) << run.status.message();
    const std::vector<ImuSample> s = imu_samples(run.out);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[1].t, 2000);
    EXPECT_EQ(s[1].gyro, Vec3(0.1, 0.2, 0.3));  // the first of the two rows is kept
    EXPECT_EQ(run.reporter.counter("rows_rejected_repeated"), 1);
    ASSERT_EQ(run.reporter.warnings.size(), 1u);
    EXPECT_EQ(run.reporter.warnings[0],
              file + ":4: timestamp 2000 ns repeats the previous row's (line 3); row skipped");
  }
  const SourceRun run = read(imu_params("repeated.csv", "format: euroc\non_bad_row: error"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), file +
                             ":4: timestamp 2000 ns repeats the previous row's (line 3) (on_bad_row: error; use skip "
                             "to drop such rows)");
}

TEST(ImuCsv, EmptyFileIsAnError) {
  const SourceRun run = read(euroc_params("empty.csv"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("empty.csv") + ": file is empty");
}

TEST(ImuCsv, HeaderOnlyFileIsAnError) {
  const SourceRun run = read(euroc_params("header_only.csv"));
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("header_only.csv") + ": no data rows (1 line of header, comments or blanks)");
}

TEST(ImuCsv, AcceptsCrlfAndNoTrailingNewline) {
  const SourceRun run = read(euroc_params("crlf.csv"));
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<ImuSample> s = imu_samples(run.out);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1000);
  EXPECT_EQ(s[1].accel, Vec3(4.0, 5.0, 6.0));
  EXPECT_EQ(s[2].t, 3000);
  EXPECT_EQ(s[2].accel, Vec3(7.0, 8.0, 9.0));  // the last field has no terminator at all
}

TEST(ImuCsv, MissingFileIsAnError) {
  const std::string missing = data_path("no_such_file.csv");
  // The engine refuses a path that does not exist when it reads the configuration ...
  const std::string errors = param_errors(kImuCsvParams, "path: " + missing);
  EXPECT_NE(errors.find("path: file '" + missing + "' does not exist"), std::string::npos) << errors;
  // ... and a file gone by the time the source reads it is the source's error.
  Params p = euroc_params("euroc_imu.csv");
  p.set("path", missing);
  const SourceRun run = read(p);
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), missing + ": cannot open: No such file or directory");
}

TEST(ImuCsv, GenerateBeforeStartIsAnError) {
  ImuCsvSource source;
  ASSERT_TRUE(source.configure(euroc_params("euroc_imu.csv")));
  RecordingEmitter emitter;
  const Status s = source.generate(emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "imu_csv: generate() before start() (no reporter)");
}

}  // namespace
}  // namespace slvnav::csv_io
