// Number formatting for the output files and tables (output.cpp, monte_carlo.cpp, trajectory_metrics.cpp):
// std::to_chars into one growing string.
//
// The text is byte for byte what printf writes for the same conversion ("%.*f", "%.9g", "%lld", "%0*lld"), in the C
// locale whatever the process's locale. The floating-point conversions (text_format.cpp) round the exact binary
// value in 128-bit integer arithmetic where the result fits 64 bits and fall back to std::to_chars with a precision
// (specified "as if by printf") elsewhere: about five times faster than that to_chars, which was in turn several
// times faster than snprintf (whose per-call cost, and glibc's slower positional path once a library such as
// libquadmath registers printf hooks, dominated writing the per-sample CSV rows).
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

/// printf "%.*f" of v into [out, end) (end - out >= 400 holds any double at decimals <= 19); returns the end of the
/// text. Throws std::length_error when the buffer is too small.
char* format_fixed(char* out, char* end, double v, int decimals);
/// printf "%.9g" of v into [out, end) (end - out >= 400); returns the end of the text.
char* format_general9(char* out, char* end, double v);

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
  TextBuffer& fixed(double v, int decimals) {
    char buf[400];
    append(buf, format_fixed(buf, buf + sizeof buf, v, decimals));
    return *this;
  }
  /// printf "%.9g" (9 significant digits, the shortest of fixed and exponent notation).
  TextBuffer& general9(double v) {
    char buf[400];
    append(buf, format_general9(buf, buf + sizeof buf, v));
    return *this;
  }
  /// printf "%lld" (any integer type).
  template <typename Int>
  TextBuffer& integer(Int v) {
    char buf[24];
    append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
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
  // (pointer, length): the iterator-pair append goes through string::_M_replace, twice the instructions.
  void append(const char* begin, const char* end) { text_.append(begin, static_cast<std::size_t>(end - begin)); }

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
