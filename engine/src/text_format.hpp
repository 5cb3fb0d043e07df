// Number formatting for the output files and tables (output.cpp, monte_carlo.cpp, trajectory_metrics.cpp):
// std::to_chars into one growing string.
//
// The text is byte for byte what printf writes for the same conversion ("%.*f", "%.9g", "%lld", "%0*lld"): to_chars
// with a precision is specified "as if by printf" in the C locale, and both round correctly. It is independent of
// the locale and several times faster than snprintf, whose per-call cost (and glibc's slower positional path once a
// library such as libquadmath registers printf hooks) dominated writing the per-sample CSV rows.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace slvnav::engine {

/// Appends formatted values to a string that becomes one output file.
class TextBuffer {
 public:
  /// Room for `bytes` more characters (callers reserve a whole file's estimated size once).
  void reserve(std::size_t bytes) { text_.reserve(text_.size() + bytes); }

  TextBuffer& put(char c) {
    text_.push_back(c);
    return *this;
  }
  TextBuffer& put(std::string_view s) {
    text_.append(s);
    return *this;
  }
  /// printf "%.*f" (decimals after the point).
  TextBuffer& fixed(double v, int decimals) { return convert(v, std::chars_format::fixed, decimals); }
  /// printf "%.9g" (9 significant digits, the shortest of fixed and exponent notation).
  TextBuffer& general9(double v) { return convert(v, std::chars_format::general, 9); }
  /// printf "%lld" (any integer type).
  template <typename Int>
  TextBuffer& integer(Int v) {
    char buf[24];
    const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
    text_.append(buf, r.ptr);
    return *this;
  }
  /// printf "%0<width>lld": zero-padded to `width` characters, the sign (if any) counted in the width.
  TextBuffer& zero_padded(std::int64_t v, int width) {
    char buf[24];
    const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
    const bool negative = v < 0;
    const char* digits = buf + (negative ? 1 : 0);
    if (negative) text_.push_back('-');
    for (int n = static_cast<int>(r.ptr - buf); n < width; ++n) text_.push_back('0');
    text_.append(digits, static_cast<std::size_t>(r.ptr - digits));
    return *this;
  }

  void clear() { text_.clear(); }
  std::size_t size() const { return text_.size(); }
  const std::string& str() const { return text_; }
  std::string take() { return std::move(text_); }

 private:
  TextBuffer& convert(double v, std::chars_format format, int precision) {
    // 1e308 in fixed notation with 9 decimals is 318 characters; 400 holds any double at the precisions used here.
    char buf[400];
    const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v, format, precision);
    if (r.ec != std::errc()) throw std::length_error("TextBuffer: a number did not fit its conversion buffer");
    text_.append(buf, r.ptr);
    return *this;
  }

  std::string text_;
};

/// The six error channels' column heads of the console tables (RMSE, Monte Carlo), each right-aligned in `width`.
inline std::string channel_column_heads(std::size_t width) {
  std::string out;
  for (const char* c : {"Roll/deg", "Pitch/deg", "Head/deg", "East/m", "North/m", "Height/m"}) {
    const std::string head(c);
    if (head.size() < width) out.append(width - head.size(), ' ');
    out += head;
  }
  return out;
}

/// One number of a console table (format_table, format_trajectory_metrics), right-aligned in `width`: printf's
/// "%.4f", or "%.3e" from 1e4 on (a diverged method stays readable); "n/a" when there is no value.
inline std::string table_cell(bool has_value, double v, int width) {
  char buf[48];
  if (!has_value) std::snprintf(buf, sizeof buf, "%*s", width, "n/a");
  else std::snprintf(buf, sizeof buf, std::abs(v) >= 1e4 ? "%*.3e" : "%*.4f", width, v);
  return buf;
}

}  // namespace slvnav::engine
