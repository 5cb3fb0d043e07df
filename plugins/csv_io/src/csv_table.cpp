#include <slvnav_csv_io/csv_table.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <system_error>

#include <sys/stat.h>

namespace slvnav::csv_io {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string_view trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && is_blank(s[b])) ++b;
  while (e > b && is_blank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

std::string quoted(std::string_view s) {
  constexpr std::size_t kMaxShown = 40;  // a runaway field (wrong delimiter) must not flood the log
  std::string q = "'";
  q.append(s.substr(0, kMaxShown));
  if (s.size() > kMaxShown) q += "...";
  q += "'";
  return q;
}

std::string column_text(const Column& c) { return "column " + c.name + " (index " + std::to_string(c.index) + ")"; }

constexpr std::int64_t kPow10[] = {1, 10, 100, 1'000, 10'000, 100'000, 1'000'000, 10'000'000, 100'000'000,
                                   1'000'000'000};

}  // namespace

std::string where(const std::string& file, std::int64_t line) { return file + ":" + std::to_string(line) + ": "; }

int split_fields(std::string_view line, Delimiter delimiter, std::array<std::string_view, kMaxFields>& fields) {
  int n = 0;
  if (delimiter == Delimiter::kWhitespace) {
    std::size_t i = 0;
    const std::size_t len = line.size();
    for (;;) {
      while (i < len && is_blank(line[i])) ++i;
      if (i >= len) break;
      std::size_t j = i;
      while (j < len && !is_blank(line[j])) ++j;
      if (n < kMaxFields) fields[static_cast<std::size_t>(n)] = line.substr(i, j - i);
      ++n;
      i = j;
    }
    return n;
  }
  const char sep = delimiter == Delimiter::kComma ? ',' : delimiter == Delimiter::kSemicolon ? ';' : '\t';
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = line.find(sep, start);
    const std::string_view field =
        pos == std::string_view::npos ? line.substr(start) : line.substr(start, pos - start);
    if (n < kMaxFields) fields[static_cast<std::size_t>(n)] = trim(field);
    ++n;
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return n;
}

ParseResult parse_real(std::string_view text, double& value) {
  if (text.empty()) return ParseResult::kEmpty;
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (*begin == '+') {  // from_chars follows strtod except for the plus sign
    ++begin;
    if (begin == end || *begin == '+' || *begin == '-') return ParseResult::kNotNumber;
  }
  const auto [ptr, ec] = std::from_chars(begin, end, value, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves `value` untouched and does not say which way it failed: the exponent's sign does.
    const std::string_view s(begin, static_cast<std::size_t>(end - begin));
    const std::size_t e = s.find_first_of("eE");
    const bool overflow = e == std::string_view::npos || e + 1 >= s.size() || s[e + 1] != '-';
    if (ptr != end) return ParseResult::kNotNumber;
    const double sign = s.front() == '-' ? -1.0 : 1.0;
    value = overflow ? sign * std::numeric_limits<double>::infinity() : sign * 0.0;
    return ParseResult::kOk;
  }
  if (ec != std::errc() || ptr != end) return ParseResult::kNotNumber;
  return ParseResult::kOk;
}

ParseResult parse_timestamp(std::string_view text, int exponent, Timestamp& t_ns) {
  if (text.empty()) return ParseResult::kEmpty;
  if (exponent < 0 || exponent > 9) return ParseResult::kOutOfRange;
  std::size_t i = 0;
  bool negative = false;
  if (text[0] == '+' || text[0] == '-') {
    negative = text[0] == '-';
    i = 1;
  }
  constexpr std::uint64_t kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  std::uint64_t whole = 0;
  int whole_digits = 0;
  for (; i < text.size() && is_digit(text[i]); ++i, ++whole_digits) {
    const std::uint64_t d = static_cast<std::uint64_t>(text[i] - '0');
    if (whole > (kMax - d) / 10) return ParseResult::kOutOfRange;
    whole = whole * 10 + d;
  }
  std::uint64_t fraction = 0;  // the first `exponent` fraction digits, as an integer count of ns
  int fraction_digits = 0;
  bool any_fraction = false;
  bool round_up = false;
  if (i < text.size() && text[i] == '.') {
    ++i;
    for (; i < text.size() && is_digit(text[i]); ++i) {
      const int d = text[i] - '0';
      if (fraction_digits < exponent) {
        fraction = fraction * 10 + static_cast<std::uint64_t>(d);
      } else if (fraction_digits == exponent) {
        round_up = d >= 5;  // the first digit below 1 ns decides: half away from zero
      }
      if (fraction_digits <= exponent) ++fraction_digits;
      any_fraction = true;
    }
  }
  if (i != text.size() || (whole_digits == 0 && !any_fraction)) return ParseResult::kNotNumber;
  for (int k = std::min(fraction_digits, exponent); k < exponent; ++k) fraction *= 10;
  const std::uint64_t scale = static_cast<std::uint64_t>(kPow10[exponent]);
  const std::uint64_t low = fraction + (round_up ? 1u : 0u);
  if (whole > (kMax - low) / scale) return ParseResult::kOutOfRange;
  const std::uint64_t magnitude = whole * scale + low;
  t_ns = negative ? -static_cast<Timestamp>(magnitude) : static_cast<Timestamp>(magnitude);
  return ParseResult::kOk;
}

Status read_text_file(const std::string& path, std::string& contents) {
  contents.clear();
  std::uint64_t limit = 0;
  if (Status s = input_byte_limit(limit); !s) return s;
  struct stat info {};
  // Judged before opening: opening a FIFO blocks until a writer comes, and a device never ends (/dev/zero).
  if (::stat(path.c_str(), &info) == 0 && !S_ISREG(info.st_mode) && !S_ISDIR(info.st_mode))
    return Status::error(path + ": " + not_regular_text(info.st_mode));
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return Status::error(path + ": cannot open: " + errno_text(errno));
  if (fstat(fileno(f), &info) == 0) {
    if (S_ISDIR(info.st_mode)) {  // fopen() accepts a directory on POSIX; reading it fails with EISDIR anyway
      std::fclose(f);
      return Status::error(path + ": cannot read: " + errno_text(EISDIR));
    }
    if (!S_ISREG(info.st_mode)) {  // replaced between stat() and fopen()
      std::fclose(f);
      return Status::error(path + ": " + not_regular_text(info.st_mode));
    }
    if (static_cast<std::uint64_t>(info.st_size) > limit) {
      std::fclose(f);
      return Status::error(path + ": " + too_large_text(static_cast<std::uint64_t>(info.st_size), limit));
    }
    if (info.st_size > 0) contents.reserve(static_cast<std::size_t>(info.st_size));
  }
  char buffer[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) {
    contents.append(buffer, n);
    if (contents.size() > limit) {  // a file growing while it is read
      std::fclose(f);
      contents.clear();
      return Status::error(path + ": " + too_large_text(limit + 1, limit));
    }
  }
  const bool failed = std::ferror(f) != 0;
  const int e = errno;
  std::fclose(f);
  if (failed) return Status::error(path + ": cannot read: " + errno_text(e));
  return Status::ok();
}

namespace {

// One reservation for the whole file: as many rows as `text` has lines (memchr is several times faster than
// std::count over a 4 MB log).
void reserve_rows(std::string_view text, const TableLayout& layout, NumericTable& table) {
  std::size_t line_estimate = 1;
  for (const char* p = text.data(), *end = text.data() + text.size();
       (p = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)))) != nullptr; ++p) {
    ++line_estimate;
  }
  table.t.reserve(line_estimate);
  table.lines.reserve(line_estimate);
  table.values.reserve(line_estimate * layout.values.size());
}

// Every column index of the layout lies inside the fields a row is split into.
bool layout_fits_rows(const TableLayout& layout) {
  const int usable = std::min(layout.columns, kMaxFields);
  bool ok = layout.time.index >= 0 && layout.time.index < usable;
  for (const Column& c : layout.values) ok = ok && c.index >= 0 && c.index < usable;
  for (const Column& c : layout.texts) ok = ok && c.index >= 0 && c.index < usable;
  return ok;
}

// The line of `text` that starts at `pos` (without its '\n'); moves `pos` to the next line's start.
std::string_view next_line(std::string_view text, std::size_t& pos) {
  const std::size_t nl = text.find('\n', pos);
  const std::string_view line = nl == std::string_view::npos ? text.substr(pos) : text.substr(pos, nl - pos);
  pos = nl == std::string_view::npos ? text.size() : nl + 1;
  return line;
}

// The data rows of one file, one at a time (parse_numeric_table()'s state and steps): each row is split, its
// timestamp and values parsed (format errors are fatal), then accepted or, as a bad row, rejected by the policy.
class RowParser {
 public:
  RowParser(const std::string& file, const TableLayout& layout, Reporter& reporter, NumericTable& table)
      : file_(file),
        layout_(layout),
        reporter_(reporter),
        table_(table),
        expected_(std::string("expected ") + (layout.exact ? "" : "at least ") + std::to_string(layout.columns) +
                  " columns, found ") {}

  // One data row: `content` is its line, trimmed, neither blank nor a comment.
  Status row(std::string_view content, std::int64_t line_no) {
    ++data_rows_;
    const int n = split_fields(content, layout_.delimiter, fields_);
    if (layout_.exact ? n != layout_.columns : n < layout_.columns) {
      return Status::error(where(file_, line_no) + expected_ + std::to_string(n));
    }
    Timestamp t = 0;
    if (Status s = parse_time(line_no, t); !s) return s;
    const std::size_t base = table_.values.size();
    int nonfinite = -1;
    if (Status s = parse_values(line_no, base, nonfinite); !s) return s;
    for (const Column& c : layout_.texts)
      if (fields_[static_cast<std::size_t>(c.index)].empty())
        return Status::error(where(file_, line_no) + column_text(c) + " is empty");
    return keep_or_reject(t, nonfinite, line_no, base);
  }

  // After the last line (`lines` of them in all): a file without accepted rows is an error.
  Status finish(std::int64_t lines) const {
    if (data_rows_ == 0) {
      return Status::error(file_ + ": no data rows (" + std::to_string(lines) + (lines == 1 ? " line" : " lines") +
                           " of header, comments or blanks)");
    }
    if (table_.t.empty()) {
      return Status::error(file_ + ": no data rows left: all " + std::to_string(rejected_) +
                           " rows were rejected (see the warnings)");
    }
    return Status::ok();
  }

 private:
  // A first data row that does not parse is most often an unmarked header line: say so.
  const char* header_hint() const {
    return data_rows_ == 1 ? " (a header line? start it with '#' or set skip_header_lines)" : "";
  }

  Status parse_time(std::int64_t line_no, Timestamp& t) const {
    const std::string_view t_text = fields_[static_cast<std::size_t>(layout_.time.index)];
    switch (parse_timestamp(t_text, layout_.time_exponent, t)) {
      case ParseResult::kOk: break;
      case ParseResult::kEmpty:
        return Status::error(where(file_, line_no) + column_text(layout_.time) + " is empty");
      case ParseResult::kNotNumber:
        return Status::error(where(file_, line_no) + column_text(layout_.time) + ": " + quoted(t_text) +
                             " is not a decimal timestamp (digits with an optional fraction, no exponent)" +
                             header_hint());
      case ParseResult::kOutOfRange:
        return Status::error(where(file_, line_no) + column_text(layout_.time) + ": " + quoted(t_text) +
                             " is out of the int64 nanosecond range");
    }
    return Status::ok();
  }

  // Appends the row's values to the table from index `base` on; `nonfinite` = the index (in layout.values) of the
  // first NaN/inf, or -1.
  Status parse_values(std::int64_t line_no, std::size_t base, int& nonfinite) {
    table_.values.resize(base + layout_.values.size());
    for (std::size_t k = 0; k < layout_.values.size(); ++k) {
      const Column& c = layout_.values[k];
      const std::string_view v_text = fields_[static_cast<std::size_t>(c.index)];
      double v = 0.0;
      const ParseResult r = parse_real(v_text, v);
      if (r == ParseResult::kEmpty) return Status::error(where(file_, line_no) + column_text(c) + " is empty");
      if (r != ParseResult::kOk) {
        return Status::error(where(file_, line_no) + column_text(c) + ": " + quoted(v_text) + " is not a number" +
                             header_hint());
      }
      table_.values[base + k] = v;
      if (nonfinite < 0 && !std::isfinite(v)) nonfinite = static_cast<int>(k);
    }
    return Status::ok();
  }

  // Keeps the parsed row (its values start at `base`) unless it is a bad row: a NaN/inf value, or a timestamp not
  // later than the last kept row's.
  Status keep_or_reject(Timestamp t, int nonfinite, std::int64_t line_no, std::size_t base) {
    if (nonfinite >= 0) {
      const Column& c = layout_.values[static_cast<std::size_t>(nonfinite)];
      table_.values.resize(base);
      return bad_row("rows_rejected_nonfinite", where(file_, line_no) + column_text(c) + " is not finite (" +
                                                    quoted(fields_[static_cast<std::size_t>(c.index)]) + ")");
    }
    if (have_last_ && t <= last_t_) {
      const bool repeated = t == last_t_;
      const std::string message =
          where(file_, line_no) + "timestamp " + std::to_string(t) + " ns " +
          (repeated ? "repeats the previous row's (line " + std::to_string(last_line_) + ")"
                    : "goes backwards (previous row, line " + std::to_string(last_line_) + ", has " +
                          std::to_string(last_t_) + " ns)");
      table_.values.resize(base);
      return bad_row(repeated ? "rows_rejected_repeated" : "rows_rejected_backwards", message);
    }
    table_.t.push_back(t);
    table_.lines.push_back(line_no);
    for (const Column& c : layout_.texts) table_.texts.emplace_back(fields_[static_cast<std::size_t>(c.index)]);
    last_t_ = t;
    last_line_ = line_no;
    have_last_ = true;
    return Status::ok();
  }

  // A bad row: dropped and reported in skip mode, fatal in error mode (csv_io::bad_row), counted for the "no data
  // rows left" message.
  Status bad_row(const char* counter, const std::string& message) {
    Status s = csv_io::bad_row(layout_.bad_rows, reporter_, counter, message);
    if (s) ++rejected_;
    return s;
  }

  const std::string& file_;
  const TableLayout& layout_;
  Reporter& reporter_;
  NumericTable& table_;
  const std::string expected_;
  std::array<std::string_view, kMaxFields> fields_;
  std::int64_t data_rows_ = 0;
  std::int64_t rejected_ = 0;
  Timestamp last_t_ = 0;
  std::int64_t last_line_ = 0;
  bool have_last_ = false;
};

}  // namespace

Status parse_numeric_table(std::string_view text, const std::string& file, const TableLayout& layout,
                           Reporter& reporter, NumericTable& table) {
  table = NumericTable{};
  table.width = static_cast<int>(layout.values.size());
  table.text_width = static_cast<int>(layout.texts.size());
  if (text.empty()) return Status::error(file + ": file is empty");
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  reserve_rows(text, layout, table);
  if (!layout_fits_rows(layout)) {
    return Status::error(file + ": internal error: a column index is outside the row layout");
  }
  RowParser rows(file, layout, reporter, table);
  std::int64_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::string_view line = next_line(text, pos);
    ++line_no;
    if (line_no <= layout.skip_header_lines) continue;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string_view content = trim(line);
    if (content.empty() || content.front() == '#') continue;
    if (Status s = rows.row(content, line_no); !s) return s;
  }
  return rows.finish(line_no);
}

namespace {

std::string duration_text(Timestamp ns) {
  char buffer[48];
  const double s = static_cast<double>(ns) * 1e-9;
  if (s < 1.0) std::snprintf(buffer, sizeof(buffer), "%.2f ms", s * 1e3);
  else std::snprintf(buffer, sizeof(buffer), "%.3f s", s);
  return buffer;
}

}  // namespace

Status bad_row(BadRowPolicy policy, Reporter& reporter, const char* counter, const std::string& message) {
  if (policy != BadRowPolicy::kSkip) return Status::error(message + " (on_bad_row: error; use skip to drop such rows)");
  reporter.count(counter, 1);
  reporter.warn(message + "; row skipped");
  return Status::ok();
}

Status check_sampling_gaps(const NumericTable& table, const std::string& file, const GapPolicy& policy,
                           Reporter& reporter) {
  const std::size_t n = table.rows();
  if (n < 3) return Status::ok();
  std::vector<Timestamp> steps(n - 1);
  for (std::size_t i = 1; i < n; ++i) steps[i - 1] = table.t[i] - table.t[i - 1];
  // The median, not the mean: a few long gaps must not raise the nominal period they are judged against.
  std::vector<Timestamp> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const Timestamp median = sorted[sorted.size() / 2];
  const double threshold = policy.warn_factor * static_cast<double>(median);
  std::int64_t first_fatal = -1;
  std::int64_t fatal_count = 0;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Timestamp dt = steps[i];
    if (static_cast<double>(dt) <= threshold) continue;
    const double ratio = static_cast<double>(dt) / static_cast<double>(median);
    const std::int64_t missing = std::max<std::int64_t>(0, std::llround(ratio) - 1);
    if (policy.max_gap_ns > 0 && dt > policy.max_gap_ns) {
      if (first_fatal < 0) first_fatal = static_cast<std::int64_t>(i);
      ++fatal_count;
      continue;
    }
    reporter.count("imu_gaps", 1);
    reporter.count("imu_samples_missing", missing);
    char factor[32];
    std::snprintf(factor, sizeof(factor), "%.1f", ratio);
    reporter.warn(where(file, table.lines[i + 1]) + "gap of " + duration_text(dt) +
                  " before this row (previous row: line " + std::to_string(table.lines[i]) + "), " + factor +
                  " times the median step of " + duration_text(median) + " (about " + std::to_string(missing) +
                  " samples missing)");
  }
  if (first_fatal >= 0) {
    const std::size_t i = static_cast<std::size_t>(first_fatal);
    char limit[32];
    std::snprintf(limit, sizeof(limit), "%g", static_cast<double>(policy.max_gap_ns) * 1e-9);
    return Status::error(where(file, table.lines[i + 1]) + "gap of " + duration_text(steps[i]) +
                         " before this row (previous row: line " + std::to_string(table.lines[i]) + ") exceeds " +
                         policy.max_key + " = " + limit + " (median step " + duration_text(median) + ")" +
                         (fatal_count > 1 ? "; " + std::to_string(fatal_count) + " gaps exceed it" : "") +
                         ": the INS would integrate blind across it; cut the log there, or raise " + policy.max_key +
                         " (0 = no limit)");
  }
  return Status::ok();
}

Status read_numeric_table(const std::string& path, const TableLayout& layout, Reporter& reporter,
                          NumericTable& table) {
  std::string contents;
  if (Status s = read_text_file(path, contents); !s) return s;
  return parse_numeric_table(contents, path, layout, reporter, table);
}

}  // namespace slvnav::csv_io
