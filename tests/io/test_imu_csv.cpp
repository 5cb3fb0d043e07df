// imu_csv: formats, units, frames, the bad-row policy and the message each bad file must produce.
#include "fakes.hpp"

#include <slvnav_csv_io/imu_csv.hpp>

#include <gtest/gtest.h>

namespace slvnav::csv_io {
namespace {

using slvnav::testing::data_path;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

constexpr double kStandardGravity = 9.80665;  // written out here independently of the plugin

Params euroc_params(const std::string& file) {
  Params p;
  p.set("path", data_path(file));
  p.set("format", std::string("euroc"));
  return p;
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
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  ASSERT_TRUE(testing::run_source(source, euroc_params("euroc_imu.csv"), reporter, emitter));
  const std::vector<ImuSample> s = imu_samples(emitter);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1403715273262142976LL);
  EXPECT_EQ(s[1].t, 1403715273267142912LL);
  EXPECT_EQ(s[2].t, 1403715273272143104LL);
  EXPECT_EQ(s[0].gyro, Vec3(-0.0020943951023931952, 0.017453292519943295, 0.07749261878854824));
  EXPECT_EQ(s[2].accel, Vec3(9.0384624166666665, 0.14709974999999997, -3.6693215416666662));
  EXPECT_TRUE(reporter.warnings.empty());
  EXPECT_TRUE(reporter.counters.empty());
}

TEST(ImuCsv, RotatesIntoTheBodyFrame) {
  // C_sb with body z = sensor x, body y = -sensor y, body x = sensor z (the EuRoC MAV's IMU x points up).
  Params p = euroc_params("euroc_imu.csv");
  p.set("sensor_to_body", std::vector<double>{0, 0, 1, 0, -1, 0, 1, 0, 0});
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  ASSERT_TRUE(testing::run_source(source, p, reporter, emitter));
  const std::vector<ImuSample> s = imu_samples(emitter);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_DOUBLE_EQ(s[0].gyro.x(), 0.07749261878854824);
  EXPECT_DOUBLE_EQ(s[0].gyro.y(), -0.017453292519943295);
  EXPECT_DOUBLE_EQ(s[0].gyro.z(), -0.0020943951023931952);
  EXPECT_DOUBLE_EQ(s[0].accel.x(), -3.6938381666666662);
  EXPECT_DOUBLE_EQ(s[0].accel.y(), -0.13075533333333333);
  EXPECT_DOUBLE_EQ(s[0].accel.z(), 9.0874956666666655);
}

TEST(ImuCsv, ReadsGenericColumnsWithDegreesAndG) {
  Params p;
  p.set("path", data_path("generic_imu.csv"));
  p.set("format", std::string("generic"));
  p.set("columns", std::string("t=3, gx=6, gy=5, gz=4, ax=0, ay=1, az=2"));
  p.set("time_unit", std::string("ms"));
  p.set("gyro_unit", std::string("deg_s"));
  p.set("accel_unit", std::string("g"));
  p.set("skip_header_lines", std::int64_t{1});
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  ASSERT_TRUE(testing::run_source(source, p, reporter, emitter));
  const std::vector<ImuSample> s = imu_samples(emitter);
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

TEST(ImuCsv, GenericWithoutSkippingTheHeaderSaysWhy) {
  Params p;
  p.set("path", data_path("generic_imu.csv"));
  p.set("format", std::string("generic"));
  p.set("columns", std::string("t=3,gx=6,gy=5,gz=4,ax=0,ay=1,az=2"));
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, p, reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("generic_imu.csv") +
                             ":1: column t (index 3): 'time_ms' is not a decimal timestamp (digits with an optional "
                             "fraction, no exponent) (a header line? start it with '#' or set skip_header_lines)");
  EXPECT_TRUE(emitter.samples.empty());
}

TEST(ImuCsv, GenericRowShorterThanTheMapIsAnError) {
  Params p;
  p.set("path", data_path("generic_imu.csv"));
  p.set("format", std::string("generic"));
  p.set("columns", std::string("t=3,gx=6,gy=5,gz=4,ax=0,ay=1,az=8"));  // the file has 8 columns, 0..7
  p.set("time_unit", std::string("ms"));
  p.set("skip_header_lines", std::int64_t{1});
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, p, reporter, emitter);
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
    Params p;
    p.set("path", data_path("generic_imu.csv"));
    p.set("format", std::string("generic"));
    p.set("columns", std::string(c.columns));
    ImuCsvSource source;
    const Status s = source.configure(p);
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
  ImuCsvSource source;
  const Status s = source.configure(Params{});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "path: required parameter is missing");
}

TEST(ImuCsv, MissingColumnIsAnError) {
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, euroc_params("missing_column.csv"), reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("missing_column.csv") + ":4: expected 7 columns, found 5");
  EXPECT_TRUE(emitter.samples.empty());  // nothing half-emitted
}

TEST(ImuCsv, NonNumericFieldNamesTheColumn) {
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, euroc_params("non_numeric.csv"), reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("non_numeric.csv") + ":3: column w_RS_S_y (index 2): 'abc' is not a number");
}

TEST(ImuCsv, NonFiniteRowsAreSkippedCountedAndWarned) {
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  ASSERT_TRUE(testing::run_source(source, euroc_params("nan.csv"), reporter, emitter));
  const std::vector<ImuSample> s = imu_samples(emitter);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1000);
  EXPECT_EQ(s[1].t, 3000);
  EXPECT_EQ(s[2].t, 5000);
  EXPECT_EQ(reporter.counter("rows_rejected_nonfinite"), 2);
  ASSERT_EQ(reporter.warnings.size(), 2u);
  const std::string file = data_path("nan.csv");
  EXPECT_EQ(reporter.warnings[0], file + ":3: column a_RS_S_x (index 4) is not finite ('nan'); row skipped");
  EXPECT_EQ(reporter.warnings[1], file + ":5: column w_RS_S_z (index 3) is not finite ('inf'); row skipped");
}

TEST(ImuCsv, NonFiniteRowFailsInErrorMode) {
  Params p = euroc_params("nan.csv");
  p.set("on_bad_row", std::string("error"));
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, p, reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("nan.csv") +
                             ":3: column a_RS_S_x (index 4) is not finite ('nan') (on_bad_row: error; use skip to "
                             "drop such rows)");
  EXPECT_TRUE(emitter.samples.empty());
  EXPECT_TRUE(reporter.counters.empty());
}

TEST(ImuCsv, BackwardsTimestampIsSkippedOrFatal) {
  const std::string file = data_path("backwards.csv");
  {
    ImuCsvSource source;
    RecordingReporter reporter;
    RecordingEmitter emitter;
    ASSERT_TRUE(testing::run_source(source, euroc_params("backwards.csv"), reporter, emitter));
    const std::vector<ImuSample> s = imu_samples(emitter);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[2].t, 3000);
    EXPECT_EQ(reporter.counter("rows_rejected_backwards"), 1);
    ASSERT_EQ(reporter.warnings.size(), 1u);
    EXPECT_EQ(reporter.warnings[0],
              file + ":4: timestamp 1500 ns goes backwards (previous row, line 3, has 2000 ns); row skipped");
  }
  Params p = euroc_params("backwards.csv");
  p.set("on_bad_row", std::string("error"));
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, p, reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), file +
                             ":4: timestamp 1500 ns goes backwards (previous row, line 3, has 2000 ns) (on_bad_row: "
                             "error; use skip to drop such rows)");
}

TEST(ImuCsv, RepeatedTimestampIsSkippedOrFatal) {
  const std::string file = data_path("repeated.csv");
  {
    ImuCsvSource source;
    RecordingReporter reporter;
    RecordingEmitter emitter;
    ASSERT_TRUE(testing::run_source(source, euroc_params("repeated.csv"), reporter, emitter));
    const std::vector<ImuSample> s = imu_samples(emitter);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[1].t, 2000);
    EXPECT_EQ(s[1].gyro, Vec3(0.1, 0.2, 0.3));  // the first of the two rows is kept
    EXPECT_EQ(reporter.counter("rows_rejected_repeated"), 1);
    ASSERT_EQ(reporter.warnings.size(), 1u);
    EXPECT_EQ(reporter.warnings[0], file + ":4: timestamp 2000 ns repeats the previous row's (line 3); row skipped");
  }
  Params p = euroc_params("repeated.csv");
  p.set("on_bad_row", std::string("error"));
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, p, reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), file +
                             ":4: timestamp 2000 ns repeats the previous row's (line 3) (on_bad_row: error; use skip "
                             "to drop such rows)");
}

TEST(ImuCsv, EmptyFileIsAnError) {
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, euroc_params("empty.csv"), reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("empty.csv") + ": file is empty");
}

TEST(ImuCsv, HeaderOnlyFileIsAnError) {
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, euroc_params("header_only.csv"), reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("header_only.csv") + ": no data rows (1 line of header, comments or blanks)");
}

TEST(ImuCsv, AcceptsCrlfAndNoTrailingNewline) {
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  ASSERT_TRUE(testing::run_source(source, euroc_params("crlf.csv"), reporter, emitter));
  const std::vector<ImuSample> s = imu_samples(emitter);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1000);
  EXPECT_EQ(s[1].accel, Vec3(4.0, 5.0, 6.0));
  EXPECT_EQ(s[2].t, 3000);
  EXPECT_EQ(s[2].accel, Vec3(7.0, 8.0, 9.0));  // the last field has no terminator at all
}

TEST(ImuCsv, MissingFileIsAnError) {
  ImuCsvSource source;
  RecordingReporter reporter;
  RecordingEmitter emitter;
  const Status s = testing::run_source(source, euroc_params("no_such_file.csv"), reporter, emitter);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("no_such_file.csv") + ": cannot open: No such file or directory");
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
