// Parameter handling shared by imu_csv and mocap_csv: reading values with the entry's declared default as the
// fallback, the sensor_to_body rotation, the generic column map, and the choice words.
//
// Called from the readers' configure(). Every error names the YAML key (name + "_" + unit, or the bare name).
#pragma once

#include <slvnav_csv_io/csv_table.hpp>

#include <slvnav/nav_math.hpp>
#include <slvnav/params.hpp>
#include <slvnav/status.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace slvnav::csv_io {

/// The YAML key of a declared parameter: name + "_" + unit, or the bare name for unit-less parameters.
std::string yaml_key(const ParamSpec& spec);

/// Reads parameters by name. When a value is absent (a host that passes only what the YAML set, or a test), the
/// entry's declared default_value is parsed instead, so the default lives in one place: the ParamSpec array.
class ParamReader {
 public:
  template <std::size_t N>
  ParamReader(const Params& params, const ParamSpec (&specs)[N]) : params_(params), specs_(specs), count_(N) {}

  /// kString, kChoice, kPath.
  Status text(const char* name, std::string& out) const;
  Status integer(const char* name, std::int64_t& out) const;
  /// kReal, in SI (the engine converted the YAML unit; a declared default is converted here the same way only
  /// for the units these readers use: "" and "s").
  Status real(const char* name, double& out) const;
  Status reals(const char* name, std::vector<double>& out) const;

 private:
  const ParamSpec* find(const char* name) const;
  const Params& params_;
  const ParamSpec* specs_;
  std::size_t count_;
};

/// sensor_to_body: 9 reals, row-major C_sb (v_b = C_sb v_s). Checked orthonormal (max |C C^T - I| <= 1e-4) with
/// det +1, then replaced by the nearest rotation (polar factor) so that typed-in digits (0.70711) do not scale
/// the data; an already exact matrix (an axis permutation) is kept bit for bit.
Status rotation_from_row_major(const std::vector<double>& v, const std::string& key, Mat3& C_sb);

/// Parses a column map "t=0,gx=1,..." (0-based indices, spaces allowed). Every name must be in `allowed`, each
/// at most once, indices distinct and below kMaxFields; names in `required` must be present.
Status parse_column_map(const std::string& text, const std::string& key, const std::vector<std::string>& allowed,
                        const std::vector<std::string>& required, std::map<std::string, int>& columns);

/// The generic format's layout from a parsed column map: as many columns as the highest index + 1, extra columns
/// allowed (temperature, a sequence number), the timestamp in column "t", then `values` in that order (the
/// order the reader's row loop expects, whatever the file's column order).
void generic_layout_columns(std::map<std::string, int>& map, const std::vector<std::string>& values,
                            TableLayout& layout);

/// The options every reader shares after its format: on_bad_row (the word already read) and skip_header_lines.
Status read_table_options(const ParamReader& p, const std::string& policy, TableLayout& layout);

/// Choice words -> enums. The engine has already checked the word against the ParamSpec's choices.
Status delimiter_from_word(const std::string& word, const std::string& key, Delimiter& out);
Status policy_from_word(const std::string& word, const std::string& key, BadRowPolicy& out);
/// "ns" -> 0, "us" -> 3, "ms" -> 6, "s" -> 9 (powers of ten of nanoseconds).
Status time_exponent_from_word(const std::string& word, const std::string& key, int& out);

}  // namespace slvnav::csv_io
