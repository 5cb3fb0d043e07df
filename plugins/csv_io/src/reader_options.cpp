#include <slvnav_csv_io/reader_options.hpp>

#include <Eigen/SVD>

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>

namespace slvnav::csv_io {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : ", ") + w;
  return out;
}

}  // namespace

Status input_byte_limit(std::uint64_t& limit) {
  limit = kDefaultMaxInputBytes;
  const char* env = std::getenv("SLVNAV_MAX_INPUT_BYTES");
  if (env == nullptr || *env == '\0') return Status::ok();
  const char* end = env + std::strlen(env);
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(env, end, v, 10);
  if (ec != std::errc() || ptr != end || v == 0) {
    return Status::error("SLVNAV_MAX_INPUT_BYTES: '" + std::string(env) +
                         "' is not a whole number of at least 1 (the default is " +
                         std::to_string(kDefaultMaxInputBytes) + ")");
  }
  limit = v;
  return Status::ok();
}

std::string not_regular_text(unsigned mode) {
  const char* what = S_ISFIFO(mode)  ? "a FIFO"
                     : S_ISCHR(mode) ? "a character device"
                     : S_ISBLK(mode) ? "a block device"
                     : S_ISSOCK(mode) ? "a socket"
                                      : "not a file";
  return std::string("not a regular file (") + what +
         "): input files are read whole, and a FIFO would block while a device never ends; copy the data to a file";
}

std::string too_large_text(std::uint64_t bytes, std::uint64_t limit) {
  return "the file is " + std::to_string(bytes) + " bytes, larger than the limit of " + std::to_string(limit) +
         " bytes for an input file (about 7 bytes of memory per byte read); set SLVNAV_MAX_INPUT_BYTES to read it";
}

Status rotation_from_row_major(const std::vector<double>& v, const std::string& key, Mat3& C_sb) {
  if (v.size() != 9) {
    return Status::error(key + ": expected 9 numbers (a row-major 3x3 rotation matrix), got " +
                         std::to_string(v.size()));
  }
  Mat3 C;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) C(r, c) = v[static_cast<std::size_t>(3 * r + c)];
  }
  if (!C.allFinite()) return Status::error(key + ": contains a value that is not finite");
  constexpr double kTolerance = 1e-4;  // admits 4-5 typed digits such as 0.70711, rejects a wrong matrix
  const double deviation = (C * C.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
  char number[32];
  if (deviation > kTolerance) {
    std::snprintf(number, sizeof(number), "%.3g", deviation);
    return Status::error(key + ": not a rotation matrix: max |C C^T - I| = " + number +
                         " exceeds 1e-4 (rows must be orthonormal unit vectors)");
  }
  const double det = C.determinant();
  if (det < 0.0) {
    std::snprintf(number, sizeof(number), "%.6g", det);
    return Status::error(key + ": determinant is " + number +
                         ", a reflection; a rotation needs det +1 (flip the sign of one row)");
  }
  if (deviation <= 1e-12) {
    C_sb = C;  // keep exact matrices (axis permutations) exact
  } else {
    // Nearest rotation in the Frobenius norm (polar factor U V^T): a uniformly scaled rotation maps back to itself.
    const Eigen::JacobiSVD<Mat3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
    C_sb = svd.matrixU() * svd.matrixV().transpose();
  }
  return Status::ok();
}

Status parse_column_map(const std::string& text, const std::string& key, const std::vector<std::string>& allowed,
                        const std::vector<std::string>& required, std::map<std::string, int>& columns) {
  columns.clear();
  std::array<std::string_view, kMaxFields> items;
  const int n = split_fields(text, Delimiter::kComma, items);
  if (n > kMaxFields) return Status::error(key + ": too many entries (" + std::to_string(n) + ")");
  std::set<int> used;
  for (int i = 0; i < n; ++i) {
    const std::string_view item = items[static_cast<std::size_t>(i)];
    if (item.empty()) continue;  // tolerate "a=0,,b=1" and a trailing comma
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      return Status::error(key + ": entry '" + std::string(item) + "' is not name=index");
    }
    const std::string name(trim(item.substr(0, eq)));
    const std::string_view index_text = trim(item.substr(eq + 1));
    bool known = false;
    for (const std::string& a : allowed) known = known || a == name;
    if (!known) {
      return Status::error(key + ": unknown column name '" + name + "' (known: " + join(allowed) + ")");
    }
    int index = -1;
    const auto [ptr, ec] = std::from_chars(index_text.data(), index_text.data() + index_text.size(), index);
    if (ec != std::errc() || ptr != index_text.data() + index_text.size() || index < 0 || index >= kMaxFields) {
      return Status::error(key + ": column " + name + ": '" + std::string(index_text) +
                           "' is not a 0-based column index in [0, " + std::to_string(kMaxFields - 1) + "]");
    }
    if (columns.count(name) != 0) return Status::error(key + ": column " + name + " is given twice");
    if (!used.insert(index).second) {
      return Status::error(key + ": column index " + std::to_string(index) + " is used twice (" + name + ")");
    }
    columns[name] = index;
  }
  std::vector<std::string> missing;
  for (const std::string& r : required) {
    if (columns.count(r) == 0) missing.push_back(r);
  }
  if (!missing.empty()) return Status::error(key + ": missing column(s) " + join(missing));
  return Status::ok();
}

void generic_layout_columns(std::map<std::string, int>& map, const std::vector<std::string>& values,
                            TableLayout& layout) {
  int max_index = 0;
  for (const auto& [name, index] : map) max_index = std::max(max_index, index);
  layout.columns = max_index + 1;
  layout.exact = false;
  layout.time = {map["t"], "t"};
  for (const std::string& name : values) layout.values.push_back({map[name], name});
}

static_assert(choice_index(kDelimiterChoices, "comma") == static_cast<int>(Delimiter::kComma));
static_assert(choice_index(kDelimiterChoices, "semicolon") == static_cast<int>(Delimiter::kSemicolon));
static_assert(choice_index(kDelimiterChoices, "tab") == static_cast<int>(Delimiter::kTab));
static_assert(choice_index(kDelimiterChoices, "whitespace") == static_cast<int>(Delimiter::kWhitespace));
static_assert(choice_index(kBadRowChoices, "skip") == static_cast<int>(BadRowPolicy::kSkip));
static_assert(choice_index(kBadRowChoices, "error") == static_cast<int>(BadRowPolicy::kError));
static_assert(choice_index(kTimeUnitChoices, "s") == 3);

void read_table_options(const Params& params, TableLayout& layout) {
  layout.bad_rows = params.choice<BadRowPolicy>("on_bad_row");
  layout.skip_header_lines = params.integer("skip_header_lines");
}

void read_generic_format(const Params& params, TableLayout& layout) {
  constexpr int kTimeExponent[] = {0, 3, 6, 9};  // kTimeUnitChoices' order
  layout.delimiter = params.choice<Delimiter>("delimiter");
  layout.time_exponent = kTimeExponent[params.choice<int>("time_unit")];
}

bool sensor_yaml_auto(const Params& params) {
  return params.choice<int>("sensor_yaml") == choice_index(kSensorYamlChoices, "auto");
}

}  // namespace slvnav::csv_io
