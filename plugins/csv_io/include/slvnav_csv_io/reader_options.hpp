// Parameter handling shared by imu_csv and mocap_csv: the sensor_to_body rotation, the generic column map, and the
// choices both declare. The engine has checked every declared value (choices, bounds, lengths); what is checked
// here is what no declaration can say (a rotation matrix, a column map).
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

/// Words of the kChoice parameters both readers declare, in the order of the enums they become.
inline constexpr const char* kDelimiterChoices = "comma|semicolon|tab|whitespace";  ///< Delimiter
inline constexpr const char* kTimeUnitChoices = "ns|us|ms|s";                        ///< time_exponent_of()
inline constexpr const char* kBadRowChoices = "skip|error";                          ///< BadRowPolicy
inline constexpr const char* kSensorYamlChoices = "auto|ignore";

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

/// The options every reader shares: on_bad_row and skip_header_lines (checked by the engine).
void read_table_options(const Params& params, TableLayout& layout);

/// The generic format's delimiter and time unit ("ns" -> 0, "us" -> 3, "ms" -> 6, "s" -> 9: powers of ten of
/// nanoseconds).
void read_generic_format(const Params& params, TableLayout& layout);

/// sensor_yaml = auto.
bool sensor_yaml_auto(const Params& params);

}  // namespace slvnav::csv_io
