// libFuzzer target: the CSV tokenizer and number parsers of plugins/csv_io (csv_table.hpp) on arbitrary text, in
// memory, under the layouts the readers use: comma (EuRoC, exact column count), whitespace (TUM, times in s),
// semicolon (at least N columns, a header line skipped, bad rows are errors) and tab (ms). Besides crashes and
// sanitizer reports, an accepted table must keep the header's promises, checked here: a timestamp, `width` values and
// a source line per row, timestamps strictly increasing, lines increasing and past the skipped header, every value
// finite (NaN/inf rows are bad rows: dropped or refused).
#include "fuzz_check.hpp"
#include <slvnav_csv_io/csv_table.hpp>

#include <slvnav/testing.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <vector>

using namespace slvnav;
using namespace slvnav::csv_io;

namespace {

TableLayout layout(Delimiter d, int columns, bool exact, int time_col, int time_exponent, std::vector<int> values,
                   std::int64_t skip, BadRowPolicy policy) {
  TableLayout l;
  l.delimiter = d;
  l.columns = columns;
  l.exact = exact;
  l.time = {time_col, "t"};
  l.time_exponent = time_exponent;
  for (int v : values) l.values.push_back({v, "v" + std::to_string(v)});
  l.skip_header_lines = skip;
  l.bad_rows = policy;
  return l;
}

const std::vector<TableLayout>& layouts() {
  static const std::vector<TableLayout> all = {
      layout(Delimiter::kComma, 7, true, 0, 0, {1, 2, 3, 4, 5, 6}, 0, BadRowPolicy::kSkip),
      layout(Delimiter::kWhitespace, 8, true, 0, 9, {1, 2, 3, 4, 5, 6, 7}, 0, BadRowPolicy::kSkip),
      layout(Delimiter::kSemicolon, 3, false, 2, 3, {0, 1}, 1, BadRowPolicy::kError),
      layout(Delimiter::kTab, 2, true, 1, 6, {0}, 0, BadRowPolicy::kError),
  };
  return all;
}

void check_table(const TableLayout& l, const NumericTable& t) {
  FUZZ_CHECK(t.width == static_cast<int>(l.values.size()));
  FUZZ_CHECK(t.lines.size() == t.rows());
  FUZZ_CHECK(t.values.size() == t.rows() * static_cast<std::size_t>(t.width));
  for (std::size_t i = 0; i < t.rows(); ++i) {
    FUZZ_CHECK(t.lines[i] > l.skip_header_lines);
    if (i > 0) FUZZ_CHECK(t.t[i] > t.t[i - 1] && t.lines[i] > t.lines[i - 1]);
    for (int k = 0; k < t.width; ++k) FUZZ_CHECK(std::isfinite(t.row(i)[k]));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const TableLayout& l : layouts()) {
    testing::RecordingReporter reporter;
    NumericTable table;
    if (parse_numeric_table(text, "fuzz.csv", l, reporter, table)) check_table(l, table);
  }
  // The field parsers alone, on the first line: each must give a result for any text.
  const std::string_view line = text.substr(0, text.find('\n'));
  double value = 0.0;
  (void)parse_real(line, value);
  for (int exponent : {0, 3, 6, 9}) {
    Timestamp t = 0;
    (void)parse_timestamp(line, exponent, t);
  }
  return 0;
}
