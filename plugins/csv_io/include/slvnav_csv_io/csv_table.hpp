// CSV tokenizer and exact number parsing shared by the imu_csv and mocap_csv readers (one piece of code).
//
// Who calls what: ImuCsvSource and MocapCsvSource describe their file with a TableLayout (which 0-based column
// holds the timestamp, which columns hold the values they need, in the order they want them) and call
// read_numeric_table() from generate(), on the engine's thread for that node. The tests and the benchmark call
// the same functions directly. Nothing here knows about frames or physical units, except that timestamps come out
// as int64 nanoseconds. cross_light_image's image_folder reads a camera's data.csv with the same reader (a text
// column, TableLayout::texts, holds the image file names).
//
// Line rules: lines are numbered from 1 as in an editor; "\r\n" and "\n" both end a line, the last line may lack
// one; the first skip_header_lines lines are ignored whatever they hold; after that, blank lines and lines whose
// first non-blank character is '#' are comments. Every other line is a data row.
//
// Bad-row policy: a row with the wrong number of fields, an empty field or a field that is not a number is a
// format error (Status::error, always). A row with a NaN/inf value, or whose timestamp is not later than the last
// accepted row's, is a bad row: with BadRowPolicy::kSkip it is dropped, counted (rows_rejected_nonfinite,
// rows_rejected_backwards, rows_rejected_repeated) and warned through the Reporter with "file:line"; with kError it
// is a Status::error. Accepted rows are therefore in strictly increasing time.
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace slvnav::csv_io {

enum class Delimiter { kComma, kSemicolon, kTab, kWhitespace };
enum class BadRowPolicy { kSkip, kError };

/// Column indices a layout may use are below this (the tokenizer keeps this many field views per row).
inline constexpr int kMaxFields = 64;

/// Splits one line (without its terminator) into fields, each trimmed of spaces and tabs. kWhitespace splits on
/// runs of spaces/tabs (TUM files); the others split on their character, so "a,,b" has an empty middle field.
/// Stores the first kMaxFields fields and returns the total number of fields. No allocation.
int split_fields(std::string_view line, Delimiter delimiter, std::array<std::string_view, kMaxFields>& fields);

enum class ParseResult { kOk, kEmpty, kNotNumber, kOutOfRange };

/// Parses a real number with std::from_chars (C locale, never the process locale). Accepts an optional leading
/// '+', "nan", "inf" and "infinity" (any case). A magnitude beyond double's range yields +-inf (and kOk), one below
/// it yields 0 or a subnormal: the caller's finiteness check decides about the first.
ParseResult parse_real(std::string_view text, double& value);

/// Parses a plain decimal timestamp ([+-]digits[.digits], no exponent) counted in units of 10^exponent ns
/// (exponent 0 = ns, 3 = us, 6 = ms, 9 = s) into integer nanoseconds exactly, without going through double: the
/// integer and fraction digits are accumulated as integers; digits below 1 ns are rounded half away from zero.
/// kOutOfRange when the result does not fit int64.
ParseResult parse_timestamp(std::string_view text, int exponent, Timestamp& t_ns);

/// One column a reader needs: its 0-based index in the row and the name used in messages.
struct Column {
  int index = 0;
  std::string name;
};

/// What a reader expects of its file.
struct TableLayout {
  Delimiter delimiter = Delimiter::kComma;
  int columns = 0;    ///< fields a row must have
  bool exact = true;  ///< true: exactly `columns` fields (fixed formats); false: at least `columns` (generic maps)
  Column time;
  int time_exponent = 0;       ///< timestamp unit = 10^time_exponent ns
  std::vector<Column> values;  ///< parsed as doubles, stored in this order
  /// Kept as text, stored in this order (image_folder's file name column); an empty field is a format error.
  std::vector<Column> texts;
  std::int64_t skip_header_lines = 0;
  BadRowPolicy bad_rows = BadRowPolicy::kSkip;
};

/// The accepted rows of a file: timestamps strictly increasing, `width` doubles per row, and the 1-based source
/// line of each row (for messages about a row's meaning, such as a zero quaternion).
struct NumericTable {
  int width = 0;
  std::vector<Timestamp> t;
  std::vector<double> values;  ///< row-major, width per row
  std::vector<std::int64_t> lines;
  int text_width = 0;              ///< TableLayout::texts.size()
  std::vector<std::string> texts;  ///< row-major, text_width per row
  std::size_t rows() const { return t.size(); }
  const double* row(std::size_t i) const { return values.data() + i * static_cast<std::size_t>(width); }
  const std::string& text(std::size_t i, int k) const {
    return texts[i * static_cast<std::size_t>(text_width) + static_cast<std::size_t>(k)];
  }
};

/// The largest input file read_text_file() reads (README "Reliability"): the environment variable
/// SLVNAV_MAX_INPUT_BYTES, a whole number >= 1, or kDefaultMaxInputBytes when it is unset or empty. A reader holds
/// about 7 bytes of memory per byte of an IMU log (the text, the parsed table, the samples and the engine's
/// stream: 1 GiB took 7.2 GB), so the default of 256 MiB (about 2.8 million rows, 3.9 h at 200 Hz) costs under
/// 2 GB; EuRoC's largest imu0/data.csv is 4 MB. Another value is an error naming the variable.
inline constexpr std::uint64_t kDefaultMaxInputBytes = 256ull << 20;
Status input_byte_limit(std::uint64_t& limit);

/// "not a regular file (a FIFO): ..." and "is N bytes, larger than ...", the refusals of read_text_file().
std::string not_regular_text(unsigned mode);
std::string too_large_text(std::uint64_t bytes, std::uint64_t limit);

/// Reads a whole regular file into `contents`. Errors "<path>: cannot open: <reason>", "<path>: cannot read:
/// <reason>", "<path>: not a regular file (a FIFO) ..." (judged before opening: a FIFO would block and a device
/// such as /dev/zero never end) and "<path>: the file is N bytes, larger than the limit ..." (input_byte_limit()).
Status read_text_file(const std::string& path, std::string& contents);

/// Parses `text` (the contents of `file`, named in messages) by `layout`; see the rules at the top of this file.
/// Errors: "<file>: file is empty", "<file>: no data rows (...)", "<file>:<line>: expected 7 columns, found 5",
/// "<file>:<line>: column w_RS_S_y (index 2): 'abc' is not a number", and the bad-row messages in error mode.
Status parse_numeric_table(std::string_view text, const std::string& file, const TableLayout& layout,
                           Reporter& reporter, NumericTable& table);

/// read_text_file() followed by parse_numeric_table().
Status read_numeric_table(const std::string& path, const TableLayout& layout, Reporter& reporter,
                          NumericTable& table);

/// A bad row under `policy` (the bad-row policy above): kSkip counts it under `counter`, warns `message` plus
/// "; row skipped" and returns ok (the caller drops the row); kError returns the error `message` plus
/// " (on_bad_row: error; use skip to drop such rows)". Callers: read_numeric_table() for the rows it refuses, and a
/// reader that refuses a row after the table (imu_csv: a reading that overflows once in SI units).
Status bad_row(BadRowPolicy policy, Reporter& reporter, const char* counter, const std::string& message);

/// How check_sampling_gaps() judges the steps between accepted rows.
struct GapPolicy {
  double warn_factor = 1.5;  ///< a step longer than this multiple of the median step is a gap (counted, warned)
  Timestamp max_gap_ns = 0;  ///< a gap longer than this fails the file; 0 = no limit
  std::string max_key;       ///< the YAML key of the limit, named in the refusal ("max_gap_s")
};

/// Gaps in a table that should be sampled at a constant rate (an IMU log). The median step of the accepted rows
/// is the nominal period; every step above warn_factor times it is counted ("imu_gaps", and "imu_samples_missing"
/// = the whole periods missing) and warned with the line after the gap and the line before it. A gap above
/// max_gap_ns is an error naming the first such line (the INS would integrate across it blind). Rows skipped as
/// bad rows leave gaps too, and are judged the same way. Fewer than 3 rows: nothing to judge.
Status check_sampling_gaps(const NumericTable& table, const std::string& file, const GapPolicy& policy,
                           Reporter& reporter);

/// "<file>:<line>: ", the prefix of every row message.
std::string where(const std::string& file, std::int64_t line);

}  // namespace slvnav::csv_io
