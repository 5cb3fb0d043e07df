#include <slvnav_csv_io/reader_options.hpp>

#include <Eigen/SVD>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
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

std::string yaml_key(const ParamSpec& spec) {
  std::string key = spec.name;
  if (spec.unit != nullptr && spec.unit[0] != '\0') key += std::string("_") + spec.unit;
  return key;
}

const ParamSpec* ParamReader::find(const char* name) const {
  for (std::size_t i = 0; i < count_; ++i) {
    if (std::strcmp(specs_[i].name, name) == 0) return &specs_[i];
  }
  return nullptr;
}

Status ParamReader::text(const char* name, std::string& out) const {
  const ParamSpec* spec = find(name);
  if (spec == nullptr) return Status::error(std::string(name) + ": parameter not declared (internal error)");
  if (params_.has(name)) {
    out = params_.text(name);
    return Status::ok();
  }
  if (spec->default_value == nullptr) return Status::error(yaml_key(*spec) + ": required parameter is missing");
  out = spec->default_value;
  return Status::ok();
}

Status ParamReader::integer(const char* name, std::int64_t& out) const {
  const ParamSpec* spec = find(name);
  if (spec == nullptr) return Status::error(std::string(name) + ": parameter not declared (internal error)");
  if (params_.has(name)) {
    out = params_.integer(name);
    return Status::ok();
  }
  if (spec->default_value == nullptr) return Status::error(yaml_key(*spec) + ": required parameter is missing");
  const std::string_view d = trim(spec->default_value);
  const auto [ptr, ec] = std::from_chars(d.data(), d.data() + d.size(), out);
  if (ec != std::errc() || ptr != d.data() + d.size()) {
    return Status::error(yaml_key(*spec) + ": declared default is not an integer (internal error)");
  }
  return Status::ok();
}

Status ParamReader::real(const char* name, double& out) const {
  const ParamSpec* spec = find(name);
  if (spec == nullptr) return Status::error(std::string(name) + ": parameter not declared (internal error)");
  if (params_.has(name)) {
    out = params_.real(name);
    return Status::ok();
  }
  if (spec->default_value == nullptr) return Status::error(yaml_key(*spec) + ": required parameter is missing");
  const std::string unit = spec->unit == nullptr ? "" : spec->unit;
  if (unit != "" && unit != "s") {  // the engine's unit table is not linked here: only SI defaults are read
    return Status::error(yaml_key(*spec) + ": declared default in a non-SI unit (internal error)");
  }
  if (parse_real(trim(spec->default_value), out) != ParseResult::kOk) {
    return Status::error(yaml_key(*spec) + ": declared default is not a number (internal error)");
  }
  return Status::ok();
}

Status ParamReader::reals(const char* name, std::vector<double>& out) const {
  const ParamSpec* spec = find(name);
  if (spec == nullptr) return Status::error(std::string(name) + ": parameter not declared (internal error)");
  if (params_.has(name)) {
    out = params_.reals(name);
    return Status::ok();
  }
  if (spec->default_value == nullptr) return Status::error(yaml_key(*spec) + ": required parameter is missing");
  // The declared default is a YAML flow sequence of plain numbers, "[1, 0, 0]"; the same tokenizer reads it.
  std::string_view d = trim(spec->default_value);
  if (d.size() < 2 || d.front() != '[' || d.back() != ']') {
    return Status::error(yaml_key(*spec) + ": declared default is not a list (internal error)");
  }
  d = d.substr(1, d.size() - 2);
  std::array<std::string_view, kMaxFields> fields;
  const int n = split_fields(d, Delimiter::kComma, fields);
  out.clear();
  for (int i = 0; i < n && i < kMaxFields; ++i) {
    double v = 0.0;
    if (parse_real(fields[static_cast<std::size_t>(i)], v) != ParseResult::kOk) {
      return Status::error(yaml_key(*spec) + ": declared default is not a list of numbers (internal error)");
    }
    out.push_back(v);
  }
  return Status::ok();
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

Status delimiter_from_word(const std::string& word, const std::string& key, Delimiter& out) {
  if (word == "comma") out = Delimiter::kComma;
  else if (word == "semicolon") out = Delimiter::kSemicolon;
  else if (word == "tab") out = Delimiter::kTab;
  else if (word == "whitespace") out = Delimiter::kWhitespace;
  else return Status::error(key + ": unknown delimiter '" + word + "' (comma, semicolon, tab, whitespace)");
  return Status::ok();
}

Status policy_from_word(const std::string& word, const std::string& key, BadRowPolicy& out) {
  if (word == "skip") out = BadRowPolicy::kSkip;
  else if (word == "error") out = BadRowPolicy::kError;
  else return Status::error(key + ": unknown policy '" + word + "' (skip, error)");
  return Status::ok();
}

Status time_exponent_from_word(const std::string& word, const std::string& key, int& out) {
  if (word == "ns") out = 0;
  else if (word == "us") out = 3;
  else if (word == "ms") out = 6;
  else if (word == "s") out = 9;
  else return Status::error(key + ": unknown time unit '" + word + "' (ns, us, ms, s)");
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

Status read_table_options(const ParamReader& p, const std::string& policy, TableLayout& layout) {
  if (Status s = policy_from_word(policy, "on_bad_row", layout.bad_rows); !s) return s;
  if (Status s = p.integer("skip_header_lines", layout.skip_header_lines); !s) return s;
  if (layout.skip_header_lines < 0) return Status::error("skip_header_lines: must be >= 0");
  return Status::ok();
}

}  // namespace slvnav::csv_io
