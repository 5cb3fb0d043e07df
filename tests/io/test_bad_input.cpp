// Bad input the field's files bring (issue 10): CRLF, headers with other spacing, unmarked headers, rows out of
// order or repeated (IMU and pose files), gaps in the IMU. Each is handled, or refused with a message naming the
// file and the line.
#include "io_support.hpp"

#include <slvnav_csv_io/imu_csv.hpp>
#include <slvnav_csv_io/mocap_csv.hpp>

#include <gtest/gtest.h>

namespace slvnav::csv_io {
namespace {

using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingReporter;
using slvnav::testing::SourceRun;
using test::data_path;

Status read_imu(const Params& p, RecordingReporter& reporter, std::vector<ImuSample>& out) {
  ImuCsvSource source;
  const SourceRun run = testing::run_source(source, p, {});
  reporter = run.reporter;
  out.clear();
  for (const auto& [port, sample] : run.out.samples) out.push_back(std::get<ImuSample>(sample));
  return run.status;
}

/// imu_csv's Params (all defaults: format euroc) for `name` in tests/io/data, with further YAML lines.
Params imu_file(const std::string& name, const std::string& yaml = "") {
  return params_from_yaml(kImuCsvParams, "path: " + data_path(name) + "\n" + yaml);
}

TEST(BadInput, HeaderAndRowsWithOtherSpacingAndCrlfAreRead) {
  RecordingReporter reporter;
  std::vector<ImuSample> s;
  ASSERT_TRUE(read_imu(imu_file("spacing.csv"), reporter, s));
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].t, 1000);
  EXPECT_EQ(s[0].gyro, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(s[1].t, 2000);
  EXPECT_EQ(s[1].accel, Vec3(4.0, 5.0, 6.0));
  EXPECT_EQ(s[2].t, 3000);  // last line without a line end
  EXPECT_TRUE(reporter.warnings.empty());
}

TEST(BadInput, UnmarkedHeaderIsRefusedWithTheLineAndAHint) {
  RecordingReporter reporter;
  std::vector<ImuSample> s;
  const Status status = read_imu(imu_file("unmarked_header.csv"), reporter, s);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(), data_path("unmarked_header.csv") +
                                  ":1: column timestamp (index 0): 'timestamp [ns]' is not a decimal timestamp "
                                  "(digits with an optional fraction, no exponent) (a header line? start it with "
                                  "'#' or set skip_header_lines)");
  EXPECT_TRUE(s.empty());
  // The setting the hint names reads it.
  ASSERT_TRUE(read_imu(imu_file("unmarked_header.csv", "skip_header_lines: 1"), reporter, s));
  EXPECT_EQ(s.size(), 1u);
}

TEST(BadInput, PoseRowsOutOfOrderOrRepeatedAreSkippedOrFatal) {
  const std::string yaml = "path: " + data_path("mocap_out_of_order.csv") + "\nformat: vicon2gt\n";
  {
    MocapCsvSource source;
    const SourceRun run = testing::run_source(source, params_from_yaml(kMocapCsvParams, yaml), {});
    ASSERT_TRUE(run.status) << run.status.message();
    ASSERT_EQ(run.out.samples.size(), 4u);  // 1.0, 1.05, 1.1, 1.15 s
    EXPECT_EQ(time_of(run.out.samples[3].second), 1'150'000'000LL);
    EXPECT_EQ(run.reporter.counter("rows_rejected_backwards"), 1);
    EXPECT_EQ(run.reporter.counter("rows_rejected_repeated"), 1);
    ASSERT_EQ(run.reporter.warnings.size(), 2u);
    const std::string file = data_path("mocap_out_of_order.csv");
    EXPECT_EQ(run.reporter.warnings[0], file + ":5: timestamp 1075000000 ns goes backwards (previous row, line 4, "
                                               "has 1100000000 ns); row skipped");
    EXPECT_EQ(run.reporter.warnings[1], file + ":6: timestamp 1100000000 ns repeats the previous row's (line 4); "
                                               "row skipped");
  }
  MocapCsvSource source;
  const SourceRun run = testing::run_source(source, params_from_yaml(kMocapCsvParams, yaml + "on_bad_row: error"), {});
  const Status& s = run.status;
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), data_path("mocap_out_of_order.csv") +
                             ":5: timestamp 1075000000 ns goes backwards (previous row, line 4, has 1100000000 ns) "
                             "(on_bad_row: error; use skip to drop such rows)");
  EXPECT_TRUE(run.out.samples.empty());
}

TEST(BadInput, ImuGapsAreCountedAndWarnedWithTheirLines) {
  RecordingReporter reporter;
  std::vector<ImuSample> s;
  ASSERT_TRUE(read_imu(imu_file("gap.csv"), reporter, s));
  EXPECT_EQ(s.size(), 11u);  // a gap loses no row: the rows are all there, the samples between them are not
  EXPECT_EQ(reporter.counter("imu_gaps"), 2);
  EXPECT_EQ(reporter.counter("imu_samples_missing"), 1 + 6);
  ASSERT_EQ(reporter.warnings.size(), 2u);
  const std::string file = data_path("gap.csv");
  EXPECT_EQ(reporter.warnings[0], file + ":5: gap of 10.00 ms before this row (previous row: line 4), 2.0 times the "
                                         "median step of 5.00 ms (about 1 samples missing)");
  EXPECT_EQ(reporter.warnings[1], file + ":8: gap of 35.00 ms before this row (previous row: line 7), 7.0 times the "
                                         "median step of 5.00 ms (about 6 samples missing)");
}

TEST(BadInput, ImuGapFactorIsConfigurable) {
  // One missing sample (2x) is tolerated, seven periods are not.
  RecordingReporter reporter;
  std::vector<ImuSample> s;
  ASSERT_TRUE(read_imu(imu_file("gap.csv", "gap_warn_factor: 2.5"), reporter, s));
  EXPECT_EQ(reporter.counter("imu_gaps"), 1);
  ASSERT_EQ(reporter.warnings.size(), 1u);
  EXPECT_EQ(reporter.warnings[0].rfind(data_path("gap.csv") + ":8: gap of 35.00 ms", 0), 0u);
  // A factor below 1 would call every step a gap: the declaration refuses it.
  const std::string errors =
      testing::param_errors(kImuCsvParams, "path: " + data_path("gap.csv") + "\ngap_warn_factor: 0.5");
  EXPECT_NE(errors.find("gap_warn_factor = 0.5; violated constraint: 1 <= gap_warn_factor <= 1000000"),
            std::string::npos)
      << errors;
}

TEST(BadInput, ImuGapAboveTheLimitIsRefused) {
  Params p = imu_file("gap.csv");
  p.set("max_gap", 0.02);
  RecordingReporter reporter;
  std::vector<ImuSample> s;
  const Status status = read_imu(p, reporter, s);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(), data_path("gap.csv") +
                                  ":8: gap of 35.00 ms before this row (previous row: line 7) exceeds max_gap_s = "
                                  "0.02 (median step 5.00 ms): the INS would integrate blind across it; cut the log "
                                  "there, or raise max_gap_s (0 = no limit)");
  EXPECT_TRUE(s.empty());  // nothing is emitted from a refused file
  // 0 = no limit.
  p.set("max_gap", 0.0);
  ASSERT_TRUE(read_imu(p, reporter, s));
}

TEST(BadInput, SkippedRowsLeaveGapsThatAreJudgedToo) {
  // nan.csv: rows at 1, 2, 3, 4, 5 us, two of them NaN/inf: the accepted 1, 3, 5 us are evenly spaced, no gap.
  RecordingReporter reporter;
  std::vector<ImuSample> s;
  ASSERT_TRUE(read_imu(imu_file("nan.csv"), reporter, s));
  EXPECT_EQ(s.size(), 3u);
  EXPECT_EQ(reporter.counter("imu_gaps"), 0);
  EXPECT_EQ(reporter.counter("rows_rejected_nonfinite"), 2);
}

}  // namespace
}  // namespace slvnav::csv_io
