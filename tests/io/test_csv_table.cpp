// Unit tests of the shared tokenizer and number parsers (csv_table.hpp).
#include "io_support.hpp"

#include <slvnav_csv_io/csv_table.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace slvnav::csv_io {
namespace {

TEST(CsvTable, SplitsCommaFieldsAndTrimsBlanks) {
  std::array<std::string_view, kMaxFields> f;
  ASSERT_EQ(split_fields(" 1, 2 ,\t3,,x ", Delimiter::kComma, f), 5);
  EXPECT_EQ(f[0], "1");
  EXPECT_EQ(f[1], "2");
  EXPECT_EQ(f[2], "3");
  EXPECT_EQ(f[3], "");
  EXPECT_EQ(f[4], "x");
  EXPECT_EQ(split_fields("", Delimiter::kComma, f), 1);  // one empty field, as in any CSV reader
}

TEST(CsvTable, SplitsWhitespaceRuns) {
  std::array<std::string_view, kMaxFields> f;
  ASSERT_EQ(split_fields("  1.5 \t 2   3\t", Delimiter::kWhitespace, f), 3);
  EXPECT_EQ(f[0], "1.5");
  EXPECT_EQ(f[1], "2");
  EXPECT_EQ(f[2], "3");
}

TEST(CsvTable, CountsFieldsBeyondTheStoredOnes) {
  std::string line = "0";
  for (int i = 1; i < kMaxFields + 6; ++i) line += "," + std::to_string(i);
  std::array<std::string_view, kMaxFields> f;
  EXPECT_EQ(split_fields(line, Delimiter::kComma, f), kMaxFields + 6);
  EXPECT_EQ(f[kMaxFields - 1], std::to_string(kMaxFields - 1));
}

TEST(CsvTable, ParsesRealsLikeStrtodInTheCLocale) {
  double v = 0.0;
  ASSERT_EQ(parse_real("-0.0020943951023931952", v), ParseResult::kOk);
  EXPECT_EQ(v, -0.0020943951023931952);
  ASSERT_EQ(parse_real("+9.8e-1", v), ParseResult::kOk);
  EXPECT_EQ(v, 0.98);
  ASSERT_EQ(parse_real(".5", v), ParseResult::kOk);
  EXPECT_EQ(v, 0.5);
  ASSERT_EQ(parse_real("NaN", v), ParseResult::kOk);
  EXPECT_TRUE(std::isnan(v));
  ASSERT_EQ(parse_real("-inf", v), ParseResult::kOk);
  EXPECT_EQ(v, -std::numeric_limits<double>::infinity());
  ASSERT_EQ(parse_real("1e999", v), ParseResult::kOk);
  EXPECT_EQ(v, std::numeric_limits<double>::infinity());
  ASSERT_EQ(parse_real("-1e-999", v), ParseResult::kOk);
  EXPECT_EQ(v, 0.0);
  EXPECT_EQ(parse_real("", v), ParseResult::kEmpty);
  EXPECT_EQ(parse_real("abc", v), ParseResult::kNotNumber);
  EXPECT_EQ(parse_real("1.5x", v), ParseResult::kNotNumber);
  EXPECT_EQ(parse_real("1,5", v), ParseResult::kNotNumber);
  EXPECT_EQ(parse_real("+-1", v), ParseResult::kNotNumber);
}

TEST(CsvTable, ParsesNanosecondTimestampsExactly) {
  Timestamp t = 0;
  // Odd and beyond 2^53: a double would round it.
  ASSERT_EQ(parse_timestamp("1403715273262142977", 0, t), ParseResult::kOk);
  EXPECT_EQ(t, 1403715273262142977LL);
  EXPECT_NE(static_cast<Timestamp>(static_cast<double>(1403715273262142977LL)), 1403715273262142977LL);
  ASSERT_EQ(parse_timestamp("9223372036854775807", 0, t), ParseResult::kOk);
  EXPECT_EQ(t, std::numeric_limits<Timestamp>::max());
  EXPECT_EQ(parse_timestamp("9223372036854775808", 0, t), ParseResult::kOutOfRange);
  ASSERT_EQ(parse_timestamp("-42", 0, t), ParseResult::kOk);
  EXPECT_EQ(t, -42);
}

TEST(CsvTable, ParsesDecimalSecondsToNanosecondsExactly) {
  Timestamp t = 0;
  ASSERT_EQ(parse_timestamp("1403715274.30214", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 1403715274302140000LL);
  ASSERT_EQ(parse_timestamp("0.000000001", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 1);
  ASSERT_EQ(parse_timestamp("12", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 12'000'000'000LL);
  ASSERT_EQ(parse_timestamp("5.", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 5'000'000'000LL);
  ASSERT_EQ(parse_timestamp(".25", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 250'000'000LL);
  // Below 1 ns: the first dropped digit rounds half away from zero.
  ASSERT_EQ(parse_timestamp("1.0000000004999", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 1'000'000'000LL);
  ASSERT_EQ(parse_timestamp("1.0000000005", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 1'000'000'001LL);
  ASSERT_EQ(parse_timestamp("-1.0000000005", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, -1'000'000'001LL);
  ASSERT_EQ(parse_timestamp("1.9999999996", 9, t), ParseResult::kOk);
  EXPECT_EQ(t, 2'000'000'000LL);
  // Other units: us (10^3 ns) and ms (10^6 ns).
  ASSERT_EQ(parse_timestamp("1020.000001", 6, t), ParseResult::kOk);
  EXPECT_EQ(t, 1'020'000'001LL);
  ASSERT_EQ(parse_timestamp("7.5", 3, t), ParseResult::kOk);
  EXPECT_EQ(t, 7'500LL);
  EXPECT_EQ(parse_timestamp("9223372037", 9, t), ParseResult::kOutOfRange);
  EXPECT_EQ(parse_timestamp("1.5e9", 0, t), ParseResult::kNotNumber);
  EXPECT_EQ(parse_timestamp(".", 9, t), ParseResult::kNotNumber);
  EXPECT_EQ(parse_timestamp("-", 9, t), ParseResult::kNotNumber);
  EXPECT_EQ(parse_timestamp("", 9, t), ParseResult::kEmpty);
}

TEST(CsvTable, MissingFileNamesThePathAndTheReason) {
  std::string contents;
  const std::string path = test::data_path("does_not_exist.csv");
  const Status s = read_text_file(path, contents);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), path + ": cannot open: No such file or directory");
}

TEST(CsvTable, DirectoryIsUnreadable) {
  std::string contents;
  const std::string path = SLVNAV_TEST_DATA_DIR;
  const Status s = read_text_file(path, contents);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), path + ": cannot read: Is a directory");
}

TableLayout two_value_layout() {
  TableLayout l;
  l.columns = 3;
  l.time = {0, "t"};
  l.values = {{1, "a"}, {2, "b"}};
  return l;
}

TEST(CsvTable, SkipsHeaderLinesCommentsAndBlanks) {
  testing::RecordingReporter reporter;
  TableLayout layout = two_value_layout();
  layout.skip_header_lines = 2;
  NumericTable table;
  const std::string text = "time,a,b\nunits: ns\n\n  # comment\n10,1.5,2\n   \n20,3,4";
  ASSERT_TRUE(parse_numeric_table(text, "mem", layout, reporter, table));
  ASSERT_EQ(table.rows(), 2u);
  EXPECT_EQ(table.t[0], 10);
  EXPECT_EQ(table.lines[0], 5);
  EXPECT_EQ(table.row(1)[0], 3.0);
  EXPECT_EQ(table.row(1)[1], 4.0);
  EXPECT_EQ(table.lines[1], 7);
  EXPECT_TRUE(reporter.warnings.empty());
}

TEST(CsvTable, UnmarkedHeaderGetsAHint) {
  testing::RecordingReporter reporter;
  NumericTable table;
  const Status s = parse_numeric_table("time,a,b\n10,1,2\n", "mem", two_value_layout(), reporter, table);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(),
            "mem:1: column t (index 0): 'time' is not a decimal timestamp (digits with an optional fraction, no "
            "exponent) (a header line? start it with '#' or set skip_header_lines)");
}

TEST(CsvTable, EmptyFieldIsAnError) {
  testing::RecordingReporter reporter;
  NumericTable table;
  const Status s = parse_numeric_table("10,1,2\n20,,2\n", "mem", two_value_layout(), reporter, table);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "mem:2: column a (index 1) is empty");
}

TEST(CsvTable, TooManyColumnsInAFixedLayout) {
  testing::RecordingReporter reporter;
  NumericTable table;
  const Status s = parse_numeric_table("10,1,2,3\n", "mem", two_value_layout(), reporter, table);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "mem:1: expected 3 columns, found 4");
}

TEST(CsvTable, AllRowsRejectedIsAnError) {
  testing::RecordingReporter reporter;
  NumericTable table;
  const Status s = parse_numeric_table("10,nan,2\n20,1,inf\n", "mem", two_value_layout(), reporter, table);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "mem: no data rows left: all 2 rows were rejected (see the warnings)");
  EXPECT_EQ(reporter.counter("rows_rejected_nonfinite"), 2);
}

TEST(CsvTable, ByteOrderMarkIsIgnored) {
  testing::RecordingReporter reporter;
  NumericTable table;
  ASSERT_TRUE(parse_numeric_table("\xEF\xBB\xBF" "10,1,2\n", "mem", two_value_layout(), reporter, table));
  ASSERT_EQ(table.rows(), 1u);
  EXPECT_EQ(table.t[0], 10);
}

}  // namespace
}  // namespace slvnav::csv_io
